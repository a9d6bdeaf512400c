// Helpers for the reliability tests (bad input through the server, crash/restart, full disk,
// load): a thin client over the generated motiondb.v1 stub, distinct clip variants made from
// corpus files, the daemon's resident memory, and sqlite3 queries run with the sqlite3 shell.
// Owned by the reliability work; other tests may include it.
#pragma once

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "motiondb/v1/motiondb.grpc.pb.h"
#include "proto/grpc_code_name.h"
#include "tests/integration/daemon_harness.h"

namespace motiondb::testing {

// One channel and stub to a daemon; thread-safe (gRPC stubs are).
class Rpc {
 public:
  explicit Rpc(const std::string& address) {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(256 << 20);
    args.SetMaxSendMessageSize(256 << 20);
    channel_ = grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
    stub_ = v1::MotionDb::NewStub(channel_);
  }

  v1::MotionDb::Stub& stub() { return *stub_; }

  static void SetTimeout(grpc::ClientContext& ctx, std::chrono::milliseconds timeout) {
    ctx.set_deadline(std::chrono::system_clock::now() + timeout);
  }

  // Uploads bytes as one header then chunk_bytes-sized chunks.
  grpc::Status Upload(const std::string& name, std::string_view bytes,
                      v1::UploadClipResponse* out = nullptr,
                      std::chrono::milliseconds timeout = std::chrono::seconds(60),
                      std::size_t chunk_bytes = 1 << 20, std::int64_t size_bytes = 0) {
    v1::UploadClipResponse ignored;
    grpc::ClientContext ctx;
    SetTimeout(ctx, timeout);
    auto writer = stub_->UploadClip(&ctx, out ? out : &ignored);
    v1::UploadClipRequest header;
    header.mutable_header()->set_name(name);
    header.mutable_header()->set_size_bytes(size_bytes);
    bool open = writer->Write(header);
    for (std::size_t at = 0; open && at < bytes.size(); at += chunk_bytes) {
      v1::UploadClipRequest chunk;
      chunk.set_chunk(std::string(bytes.substr(at, chunk_bytes)));
      open = writer->Write(chunk);
    }
    writer->WritesDone();
    return writer->Finish();
  }

  grpc::Status Download(const std::string& id, std::string* bytes,
                        std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
    grpc::ClientContext ctx;
    SetTimeout(ctx, timeout);
    v1::DownloadClipRequest req;
    req.set_id(id);
    auto reader = stub_->DownloadClip(&ctx, req);
    v1::DownloadClipResponse msg;
    bytes->clear();
    while (reader->Read(&msg)) bytes->append(msg.chunk());
    return reader->Finish();
  }

  // Clip count from GetStats, or -1 when the call fails.
  long long ClipCount() {
    grpc::ClientContext ctx;
    SetTimeout(ctx, std::chrono::seconds(10));
    v1::GetStatsRequest req;
    v1::GetStatsResponse resp;
    if (!stub_->GetStats(&ctx, req, &resp).ok()) return -1;
    return resp.clips();
  }

 private:
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::MotionDb::Stub> stub_;
};

// "CODE: message" for failure output.
inline std::string Describe(const grpc::Status& s) {
  return std::string(GrpcCodeName(s.error_code())) + ": " + s.error_message();
}

// A distinct but valid variant k (k >= 1) of a BVH text: the first value of the first motion
// row is changed by k * 1e-4 (a negligible pose change), so its content id differs.
inline std::string BvhVariant(const std::string& text, int k) {
  std::size_t at = text.find("Frame Time:");
  if (at == std::string::npos) at = text.find("Frame time:");
  if (at == std::string::npos) return {};
  at = text.find('\n', at);
  if (at == std::string::npos) return {};
  at = text.find_first_not_of(" \t\r\n", at);
  if (at == std::string::npos) return {};
  const std::size_t end = text.find_first_of(" \t\r\n", at);
  const std::string token = text.substr(at, end - at);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", std::strtod(token.c_str(), nullptr) + k * 1e-4);
  std::string out = text;
  out.replace(at, token.size(), buf);
  return out;
}

// A clip of about `bytes` bytes: a corpus clip's motion rows repeated.
inline std::string LargeClip(const std::string& text, std::size_t bytes, int variant) {
  const std::size_t rows_at = text.find('\n', text.find("Frame Time:")) + 1;
  const std::string rows = text.substr(rows_at);
  const int rows_per_copy = static_cast<int>(std::count(rows.begin(), rows.end(), '\n'));
  std::string out = text;
  int frames = rows_per_copy;
  while (out.size() < bytes) {
    out += rows;
    frames += rows_per_copy;
  }
  const auto f = out.find("Frames:");
  out.replace(f, out.find('\n', f) - f, "Frames: " + std::to_string(frames));
  return BvhVariant(out, variant);
}

// The source files of a SQLite library (storage/sqlite/source_files.h): "ab/abcd..." names.
inline std::set<std::string> SourceFileNames(const fs::path& db) {
  std::set<std::string> out;
  const fs::path dir = db.string() + ".sources";
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out.insert(e.path().filename().string());
  }
  return out;
}

// Resident set size of a process in KiB (`field` VmRSS, or VmHWM for its peak, in
// /proc/PID/status), -1 when unreadable.
inline long RssKib(pid_t pid, const std::string& field = "VmRSS") {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) {
      return std::strtol(line.c_str() + field.size() + 1, nullptr, 10);
    }
  }
  return -1;
}

// Starts a process's VmHWM again from its VmRSS (/proc/PID/clear_refs); false when not allowed.
inline bool ResetPeakRss(pid_t pid) {
  std::ofstream out("/proc/" + std::to_string(pid) + "/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

// Runs SQL with the sqlite3 shell (Debian package sqlite3) on a database file; returns its
// stdout (one row per line, columns separated by '|'), or "<sqlite3 failed: ...>".
inline std::string SqliteQuery(const fs::path& db, const std::string& sql,
                               const fs::path& scratch) {
  const fs::path sql_file = scratch / "query.sql";
  {
    std::ofstream out(sql_file);
    out << sql << "\n";
  }
  const std::string cmd = "sqlite3 -batch -bail " + ShellQuote(db.string()) + " < " +
                          ShellQuote(sql_file.string()) + " 2>&1";
  std::string text;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return "<sqlite3 failed: popen>";
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
  const int status = ::pclose(p);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return "<sqlite3 failed: " + text + ">";
  return text;
}

inline bool HaveSqliteShell() { return std::system("sqlite3 -version >/dev/null 2>&1") == 0; }

// Latencies in milliseconds; Percentile(0.5) is the median.
inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

}  // namespace motiondb::testing
