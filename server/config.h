// motiondbd's configuration: defaults < config file < MOTIONDB_* environment < flags.
//
// The config file is a JSON object whose keys are the names below (every key optional, unknown
// keys rejected so typos are caught), e.g.
//   { "listen": "127.0.0.1:50051", "db": "/var/lib/motiondb/motiondb.sqlite",
//     "log_format": "json", "max_clip_bytes": 104857600 }
// Each key K has the environment variable MOTIONDB_<K upper-cased> and the flag --<K with '_'
// replaced by '-'> (e.g. max_clip_bytes: MOTIONDB_MAX_CLIP_BYTES, --max-clip-bytes).
// MOTIONDB_CONFIG names the config file when --config is not given.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/status.h"

namespace motiondb::server {

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";       // host:port; loopback unless told otherwise
  std::string db = "./motiondb.sqlite";         // SQLite database file (created if absent)
  std::string log_format = "text";              // "text" | "json" (one JSON object per line)
  std::string log_level = "info";               // trace debug info warn error critical off
  std::int64_t max_message_bytes = 64ll << 20;  // largest gRPC message received or sent, bytes
  // Largest BVH upload (all chunks), bytes; at most 1,000,000,000 (one stored value).
  std::int64_t max_clip_bytes = 512ll << 20;
  std::int64_t max_frames = 1'000'000;  // largest frame count of a clip
  // Largest frames x channels of a clip, refused with RESOURCE_EXHAUSTED at its Frames: line.
  // At most 117,647,056 (storage/motion_codec.h: the clip's motion blob, should it be stored
  // again, must fit one stored value); the daemon's memory for one upload is about source bytes
  // + 8 bytes a value on SQLite (docs/security.md "Limits").
  std::int64_t max_values = 64'000'000;
  // An upload stream (UploadClip, UploadClips, Analyze) that sends no message for this long is
  // closed and its buffered bytes freed; 0 = never.
  int upload_idle_timeout_seconds = 30;
  // What all uploads in progress may hold together: received bytes plus 24 bytes a motion value
  // (server/upload_memory.h); past it an upload is refused with RESOURCE_EXHAUSTED. At least
  // max_clip_bytes + 24 x max_values (one upload at the caps), or 0 = no limit.
  std::int64_t max_upload_memory_bytes = 4ll << 30;
  // An upload that says it is at least this large (or grows to it) is written to a spool file
  // as its chunks arrive instead of being held in memory (storage/source_spool.h): in the
  // library's `.sources` folder on SQLite, else in upload_spool_dir. 0 = never.
  std::int64_t upload_spool_min_bytes = 16ll << 20;
  std::string upload_spool_dir = "/var/tmp";
  // UploadClips: clips and bytes gathered into one group (parsed in parallel, stored in one
  // transaction; a call holds at most one group in memory), and the threads that parse and
  // analyze them beside the call's own thread (0 = cores - 1, at least 1).
  // 16 MiB: groups of large clips of 64 MiB took a third more daemon CPU and ran at 131-134
  // against 181-189 MB/s (BENCHMARKS.md, large-clip ingest); 64 small clips are 2.6 MB.
  int max_batch_clips = 64;
  std::int64_t max_batch_bytes = 16ll << 20;
  int upload_threads = 0;
  // Threads that may parse and analyze one large clip of UploadClip or Analyze (0 = one per core).
  int clip_threads = 0;
  int shutdown_grace_seconds = 10;            // in-flight calls get this long to finish on SIGTERM
  std::string sqlite_synchronous = "normal";  // off | normal | full | extra
  int reader_connections = 4;                 // SQLite reader pool size, >= 1
  // Security (README "Security"). TLS is on when tls_cert and tls_key are both set (PEM files);
  // tls_client_ca (PEM) additionally requires and verifies client certificates (mutual TLS).
  std::string tls_cert;
  std::string tls_key;
  std::string tls_client_ca;
  // Bearer tokens with roles (read | write | admin), stored hashed; empty: no token checks.
  std::string tokens_file;
  // Serve on a non-loopback address without TLS and tokens. Never implied; logged loudly.
  bool insecure = false;
  // Prometheus text metrics over HTTP on host:port (GET /metrics); empty: off.
  std::string metrics_listen;
  // The web viewer (docs/web.md) over HTTP(S) on host:port; empty: off. Same listening policy,
  // TLS files and tokens as `listen`. web_root: the folder of its pages ("" = the pages
  // installed beside the binary, ../share/motiondb/web); web_three_root: three.js (Debian
  // libjs-three).
  std::string web_listen;
  std::string web_root;
  std::string web_three_root = "/usr/share/javascript/three";
  // FindSimilar (docs/search.md): libraries with at least ann_min_clips signatures (for the
  // queried settings) are answered from the candidate index, smaller ones ranked exactly.
  // ann_clip_store false makes the index's answers read their results from the database
  // instead of its in-memory clip store and feature file (for comparisons; slower).
  std::int64_t ann_min_clips = 20000;
  bool ann_clip_store = true;
  // The candidate index's files (docs/search.md): "" = beside a SQLite database, in memory
  // only on PostgreSQL (rebuilt at every start); a folder (one per replica, locked while the
  // daemon runs) = a snapshot loaded at start and caught up from the change log.
  std::string index_dir;
  // How often (ms) the daemon checks for other replicas' writes and catches its index up: the
  // bound on how long a write on one replica stays out of FindSimilar on another (plus the
  // catch-up). 0 = every FindSimilar checks (one database read a query).
  int index_poll_ms = 1000;
  // PostgreSQL: a changed index is saved to index_dir this often (seconds), which lets the
  // change log be pruned up to it; 0 = only after a build and at shutdown.
  int index_save_seconds = 600;
  // PostgreSQL: the change log is pruned below every replica's position except those not
  // refreshed for this long (seconds; a live replica refreshes it every few seconds); such a
  // replica rebuilds its index when it comes back.
  int replica_stale_seconds = 3600;
};

// The keys, in documentation order.
const std::vector<std::string>& ConfigKeys();
// The environment variable read for a key ("tokens_file" -> "MOTIONDB_TOKENS_FILE": upper case
// only) and its flag ("--tokens-file").
std::string ConfigEnvName(const std::string& key);
std::string ConfigFlagName(const std::string& key);

// Where settings come from, lowest precedence first. Each map is key -> text value (flags and
// environment are text; the file's JSON values are converted to text by LoadConfigFile).
struct ConfigSources {
  std::map<std::string, std::string> file;
  std::map<std::string, std::string> env;
  std::map<std::string, std::string> flags;
};

// Parses a JSON config file's text into key -> text. kInvalidArgument (naming the key) for an
// unknown key, a value that is not a string, number or boolean, or text that is not a JSON
// object (with the parser's message).
Result<std::map<std::string, std::string>> ParseConfigFile(const std::string& text);
Result<std::map<std::string, std::string>> LoadConfigFile(const std::string& path);

// MOTIONDB_<KEY> variables that are set, read through `getenv` (std::getenv by default).
std::map<std::string, std::string> ConfigFromEnvironment(
    const std::function<const char*(const char*)>& getenv);

// Merges the sources and validates every value (kInvalidArgument naming the key and its
// source: "flag --max-frames", "MOTIONDB_MAX_FRAMES", "config file").
Result<ServerConfig> ResolveConfig(const ConfigSources& sources);

}  // namespace motiondb::server
