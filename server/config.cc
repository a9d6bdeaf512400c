#include "server/config.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "server/upload_memory.h"
#include "storage/motion_codec.h"

namespace motiondb::server {

std::string ConfigEnvName(const std::string& key) {
  std::string out = "MOTIONDB_";
  for (char c : key) out += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

std::string ConfigFlagName(const std::string& key) {
  std::string out = "--" + key;
  std::replace(out.begin(), out.end(), '_', '-');
  return out;
}

namespace {

std::string EnvName(const std::string& key) { return ConfigEnvName(key); }
std::string FlagName(const std::string& key) { return ConfigFlagName(key); }

bool IsKey(const std::string& key) {
  const auto& keys = ConfigKeys();
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

Result<std::int64_t> ParseInt(const std::string& text, std::int64_t min, std::int64_t max) {
  std::int64_t v = 0;
  const char* end = text.data() + text.size();
  auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || p != end || text.empty()) {
    return InvalidArgument("expected an integer, got \"" + text + "\"");
  }
  if (v < min || v > max) {
    return InvalidArgument("must be between " + std::to_string(min) + " and " +
                           std::to_string(max) + ", got " + text);
  }
  return v;
}

Status OneOf(const std::string& value, std::initializer_list<const char*> allowed) {
  std::string list;
  for (const char* a : allowed) {
    if (value == a) return Status::Ok();
    if (!list.empty()) list += ", ";
    list += a;
  }
  return InvalidArgument("expected one of " + list + ", got \"" + value + "\"");
}

// Applies one key's text value to the config.
Status Apply(ServerConfig& c, const std::string& key, const std::string& v) {
  auto set_int = [&](auto& field, std::int64_t min, std::int64_t max) -> Status {
    auto r = ParseInt(v, min, max);
    if (!r.ok()) return r.status();
    field = static_cast<std::remove_reference_t<decltype(field)>>(*r);
    return Status::Ok();
  };
  if (key == "listen") {
    if (v.empty() || v.find(':') == std::string::npos) {
      return InvalidArgument("expected host:port, got \"" + v + "\"");
    }
    c.listen = v;
  } else if (key == "db") {
    if (v.empty()) return InvalidArgument("must not be empty");
    c.db = v;
  } else if (key == "log_format") {
    MOTIONDB_RETURN_IF_ERROR(OneOf(v, {"text", "json"}));
    c.log_format = v;
  } else if (key == "log_level") {
    MOTIONDB_RETURN_IF_ERROR(
        OneOf(v, {"trace", "debug", "info", "warn", "error", "critical", "off"}));
    c.log_level = v;
  } else if (key == "max_message_bytes") {
    return set_int(c.max_message_bytes, 1 << 16, std::int64_t{2047} << 20);  // gRPC int limit
  } else if (key == "max_clip_bytes") {
    return set_int(c.max_clip_bytes, 1, kMaxStoredValueBytes);
  } else if (key == "max_frames") {
    return set_int(c.max_frames, 1, 1'000'000'000);
  } else if (key == "max_values") {
    return set_int(c.max_values, 1, kMaxStoredMotionValues);
  } else if (key == "upload_idle_timeout_seconds") {
    return set_int(c.upload_idle_timeout_seconds, 0, 86400);
  } else if (key == "max_upload_memory_bytes") {
    return set_int(c.max_upload_memory_bytes, 0, std::int64_t{1} << 50);
  } else if (key == "upload_spool_min_bytes") {
    return set_int(c.upload_spool_min_bytes, 0, std::int64_t{1} << 50);
  } else if (key == "upload_spool_dir") {
    if (v.empty()) return InvalidArgument("expected a folder");
    c.upload_spool_dir = v;
  } else if (key == "max_batch_clips") {
    return set_int(c.max_batch_clips, 1, 4096);
  } else if (key == "max_batch_bytes") {
    return set_int(c.max_batch_bytes, 1, std::int64_t{1} << 40);
  } else if (key == "upload_threads") {
    return set_int(c.upload_threads, 0, 256);
  } else if (key == "clip_threads") {
    return set_int(c.clip_threads, 0, 256);
  } else if (key == "shutdown_grace_seconds") {
    return set_int(c.shutdown_grace_seconds, 0, 3600);
  } else if (key == "sqlite_synchronous") {
    MOTIONDB_RETURN_IF_ERROR(OneOf(v, {"off", "normal", "full", "extra"}));
    c.sqlite_synchronous = v;
  } else if (key == "reader_connections") {
    return set_int(c.reader_connections, 1, 64);
  } else if (key == "tls_cert") {
    c.tls_cert = v;
  } else if (key == "tls_key") {
    c.tls_key = v;
  } else if (key == "tls_client_ca") {
    c.tls_client_ca = v;
  } else if (key == "tokens_file") {
    c.tokens_file = v;
  } else if (key == "insecure") {
    MOTIONDB_RETURN_IF_ERROR(OneOf(v, {"true", "false"}));
    c.insecure = v == "true";
  } else if (key == "metrics_listen") {
    if (!v.empty() && v.find(':') == std::string::npos) {
      return InvalidArgument("expected host:port or empty, got \"" + v + "\"");
    }
    c.metrics_listen = v;
  } else if (key == "web_listen") {
    if (!v.empty() && v.find(':') == std::string::npos) {
      return InvalidArgument("expected host:port or empty, got \"" + v + "\"");
    }
    c.web_listen = v;
  } else if (key == "web_root") {
    c.web_root = v;
  } else if (key == "web_three_root") {
    c.web_three_root = v;
  } else if (key == "ann_min_clips") {
    return set_int(c.ann_min_clips, 1, std::int64_t{1} << 40);
  } else if (key == "ann_clip_store") {
    MOTIONDB_RETURN_IF_ERROR(OneOf(v, {"true", "false"}));
    c.ann_clip_store = v == "true";
  } else if (key == "index_dir") {
    c.index_dir = v;
  } else if (key == "index_poll_ms") {
    return set_int(c.index_poll_ms, 0, 3'600'000);
  } else if (key == "index_save_seconds") {
    return set_int(c.index_save_seconds, 0, 86400 * 30);
  } else if (key == "replica_stale_seconds") {
    return set_int(c.replica_stale_seconds, 1, 86400 * 365);
  } else {
    return InvalidArgument("unknown setting");
  }
  return Status::Ok();
}

}  // namespace

const std::vector<std::string>& ConfigKeys() {
  static const std::vector<std::string> keys = {"listen",
                                                "db",
                                                "log_format",
                                                "log_level",
                                                "max_message_bytes",
                                                "max_clip_bytes",
                                                "max_frames",
                                                "max_values",
                                                "upload_idle_timeout_seconds",
                                                "max_upload_memory_bytes",
                                                "upload_spool_min_bytes",
                                                "upload_spool_dir",
                                                "max_batch_clips",
                                                "max_batch_bytes",
                                                "upload_threads",
                                                "clip_threads",
                                                "shutdown_grace_seconds",
                                                "sqlite_synchronous",
                                                "reader_connections",
                                                "tls_cert",
                                                "tls_key",
                                                "tls_client_ca",
                                                "tokens_file",
                                                "insecure",
                                                "metrics_listen",
                                                "web_listen",
                                                "web_root",
                                                "web_three_root",
                                                "ann_min_clips",
                                                "ann_clip_store",
                                                "index_dir",
                                                "index_poll_ms",
                                                "index_save_seconds",
                                                "replica_stale_seconds"};
  return keys;
}

Result<std::map<std::string, std::string>> ParseConfigFile(const std::string& text) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false,
                                           /*ignore_comments=*/true);
  if (j.is_discarded()) return InvalidArgument("config file: not valid JSON");
  if (!j.is_object()) return InvalidArgument("config file: expected a JSON object");
  std::map<std::string, std::string> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    if (!IsKey(key)) return InvalidArgument("config file: unknown setting \"" + key + "\"");
    const auto& v = it.value();
    if (v.is_string()) {
      out[key] = v.get<std::string>();
    } else if (v.is_number_integer()) {
      out[key] = std::to_string(v.get<std::int64_t>());
    } else if (v.is_boolean()) {
      out[key] = v.get<bool>() ? "true" : "false";
    } else {
      return InvalidArgument("config file: \"" + key +
                             "\" must be a string, an integer or a boolean");
    }
  }
  return out;
}

Result<std::map<std::string, std::string>> LoadConfigFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound("config file " + path + ": cannot be opened");
  std::ostringstream ss;
  ss << in.rdbuf();
  auto r = ParseConfigFile(ss.str());
  if (!r.ok()) return Status(r.status().code(), path + ": " + r.status().message());
  return r;
}

std::map<std::string, std::string> ConfigFromEnvironment(
    const std::function<const char*(const char*)>& getenv) {
  std::map<std::string, std::string> out;
  for (const auto& key : ConfigKeys()) {
    if (const char* v = getenv(EnvName(key).c_str()); v != nullptr) out[key] = v;
  }
  return out;
}

Result<ServerConfig> ResolveConfig(const ConfigSources& sources) {
  ServerConfig c;
  auto apply_all = [&](const std::map<std::string, std::string>& m, auto&& describe) -> Status {
    for (const auto& [key, value] : m) {
      Status s = Apply(c, key, value);
      if (!s.ok()) return InvalidArgument(describe(key) + ": " + s.message());
    }
    return Status::Ok();
  };
  MOTIONDB_RETURN_IF_ERROR(
      apply_all(sources.file, [](const std::string& k) { return "config file \"" + k + "\""; }));
  MOTIONDB_RETURN_IF_ERROR(apply_all(sources.env, [](const std::string& k) { return EnvName(k); }));
  MOTIONDB_RETURN_IF_ERROR(
      apply_all(sources.flags, [](const std::string& k) { return "flag " + FlagName(k); }));
  // Every clip the caps accept must be storable: one upload at the caps fits the budget.
  const std::int64_t one = UploadMemory::ForOneUpload(c.max_clip_bytes, c.max_values);
  if (c.max_upload_memory_bytes != 0 && c.max_upload_memory_bytes < one) {
    return InvalidArgument("max_upload_memory_bytes " + std::to_string(c.max_upload_memory_bytes) +
                           " is below what one upload at the caps holds: max_clip_bytes + " +
                           std::to_string(UploadMemory::kBytesPerValue) +
                           " x max_values = " + std::to_string(one) + " (or 0: no limit)");
  }
  return c;
}

}  // namespace motiondb::server
