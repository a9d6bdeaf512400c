// motiondb upload PATH... [--recursive] [--tag K=V]... [--jobs N] [--batch N] [--name NAME]
//
// A clip's name is its file name, or --name for a single file. Names are unique in the library:
// a name another clip holds is refused (ALREADY_EXISTS) for that file.
// Uploads BVH files (a folder contributes its *.bvh files; with --recursive also those of its
// subfolders) in parallel: --jobs calls at a time, each an UploadClips call carrying up to
// --batch files (default 64; --batch 1, or a single file, uses UploadClip) and, past its first
// file, up to kCallBytes of them. A bad file is reported
// and the rest continue. Human output: one line per failure on stderr and a summary on stdout, with
// a progress line on stderr only when it is a terminal. --json: one JSON object per file and line,
// in input order: {path, id, name, status: created|exists|error, error}. Exit 1 if any file failed.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "client/commands.h"
#include "client/input_file.h"
#include "client/rpc_batch_upload.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

namespace fs = std::filesystem;

// The most bytes of files one UploadClips call carries past its first file. The daemon parses
// and stores a call's clips in groups of 16 MiB (max_batch_bytes); 32 MiB calls kept 4 jobs
// busy to the end of a folder of 2-4 MB clips, where 64-file calls (180 MB) left the last ones
// alone for a second (BENCHMARKS.md, large-clip ingest).
constexpr std::uintmax_t kCallBytes = std::uintmax_t{32} << 20;

struct UploadArgs {
  std::vector<std::string> paths;
  bool recursive = false;
  std::vector<std::string> tags;
  int jobs = 4;
  int batch = 64;
  std::string name;  // --name: for a single file
};

struct Outcome {
  std::string path;
  std::string id;
  std::string name;
  std::string status;  // created | exists | error
  std::string error;
};

bool IsBvh(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".bvh";
}

// Expands folders; a path that is neither a file nor a folder is kept so it is reported.
std::vector<fs::path> CollectFiles(const UploadArgs& args) {
  std::vector<fs::path> out;
  for (const auto& p : args.paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> found;
      if (args.recursive) {
        for (const auto& e : fs::recursive_directory_iterator(p, ec)) {
          if (e.is_regular_file() && IsBvh(e.path())) found.push_back(e.path());
        }
      } else {
        for (const auto& e : fs::directory_iterator(p, ec)) {
          if (e.is_regular_file() && IsBvh(e.path())) found.push_back(e.path());
        }
      }
      std::sort(found.begin(), found.end());
      out.insert(out.end(), found.begin(), found.end());
    } else {
      out.emplace_back(p);
    }
  }
  return out;
}

Outcome UploadOne(v1::MotionDb::Stub& stub, const fs::path& path,
                  const std::map<std::string, std::string>& tags, const std::string& name,
                  const GlobalOptions& global, InputBuffer& buffer) {
  Outcome o;
  o.path = path.string();
  o.name = name.empty() ? path.filename().string() : name;
  std::string_view bytes;
  if (!buffer.Read(path.string(), &bytes, &o.error)) {
    o.status = "error";
    return o;
  }
  v1::UploadHeader header;
  header.set_name(o.name);
  for (const auto& [k, v] : tags) (*header.mutable_tags())[k] = v;
  v1::UploadClipResponse response;
  grpc::Status st = UploadClip(stub, header, bytes, &response);
  if (!st.ok()) {
    o.status = "error";
    o.error = DescribeRpcError(st, global);
    return o;
  }
  o.id = response.id();
  o.name = response.clip().name();
  o.status = response.created() ? "created" : "exists";
  return o;
}

// files[first, first + n) through one UploadClips call, into outcomes[first, first + n).
void UploadBatch(v1::MotionDb::Stub& stub, const std::vector<fs::path>& files, std::size_t first,
                 std::size_t n, const std::map<std::string, std::string>& tags,
                 const GlobalOptions& global, InputBuffer& buffer, std::vector<Outcome>& outcomes) {
  // Unreadable files are answered here and not sent; sent[k] is the file of the call's clip k.
  // next() appends on this thread while on_answer reads on the call's reader thread.
  std::mutex sent_mu;
  std::vector<std::size_t> sent;
  std::size_t at = first;
  auto next = [&](BatchClip* clip) {
    for (; at < first + n; ++at) {
      Outcome& o = outcomes[at];
      o.path = files[at].string();
      o.name = files[at].filename().string();
      if (!buffer.Read(files[at].string(), &clip->view, &o.error)) {
        o.status = "error";
        continue;
      }
      clip->header.set_name(o.name);
      for (const auto& [k, v] : tags) (*clip->header.mutable_tags())[k] = v;
      std::lock_guard<std::mutex> lock(sent_mu);
      sent.push_back(at++);
      return true;
    }
    return false;
  };
  std::vector<bool> answered(n, false);
  auto on_answer = [&](const v1::UploadClipsResponse& r) {
    std::size_t i = 0;
    {
      std::lock_guard<std::mutex> lock(sent_mu);
      if (r.index() < 0 || static_cast<std::size_t>(r.index()) >= sent.size()) return;
      i = sent[static_cast<std::size_t>(r.index())];
    }
    answered[i - first] = true;
    Outcome& o = outcomes[i];
    if (r.has_error()) {
      o.status = "error";
      o.error = DescribeRpcError(
          grpc::Status(static_cast<grpc::StatusCode>(r.error().code()), r.error().message()),
          global);
      return;
    }
    o.id = r.id();
    o.name = r.clip().name();
    o.status = r.created() ? "created" : "exists";
  };
  const grpc::Status st = UploadClipsCall(stub, next, on_answer);
  const std::string lost =
      st.ok() ? std::string("no answer from the server") : DescribeRpcError(st, global);
  for (std::size_t i : sent) {
    if (answered[i - first]) continue;
    outcomes[i].status = "error";
    outcomes[i].error = lost;
  }
  // The call ended before every file was sent (the server went away): each of the rest is
  // reported too, so every file has a record and the counts add up.
  for (std::size_t i = first; i < first + n; ++i) {
    Outcome& o = outcomes[i];
    if (!o.status.empty()) continue;
    o.path = files[i].string();
    o.name = files[i].filename().string();
    o.status = "error";
    o.error = "not sent: " + lost;
  }
}

int RunUpload(const UploadArgs& args, const GlobalOptions& global) {
  std::map<std::string, std::string> tags;
  std::string bad;
  if (!ParseTags(args.tags, &tags, &bad)) {
    return ReportUsageError("--tag expects K=V, got \"" + bad + "\"");
  }
  if (args.jobs < 1 || args.jobs > 64) return ReportUsageError("--jobs must be 1..64");
  if (args.batch < 1 || args.batch > 100000) return ReportUsageError("--batch must be 1..100000");
  // A file named on the command line that cannot be read is bad input (exit 2, the system's
  // reason), found before anything is uploaded; a file found in a folder is reported on its own.
  for (const auto& p : args.paths) {
    std::error_code ec;
    std::string error;
    if (!fs::is_directory(p, ec) && !CanReadInputFile(p, &error)) return ReportUsageError(error);
  }
  const std::vector<fs::path> files = CollectFiles(args);
  if (files.empty()) return ReportUsageError("no .bvh files found");
  if (!args.name.empty() && files.size() != 1) {
    return ReportUsageError("--name names a single file; " + std::to_string(files.size()) +
                            " files were given (folder uploads are named by file name)");
  }

  // The calls: runs of consecutive files. Capped in bytes too, so that a folder of large clips
  // is shared out among the jobs in pieces small enough that none is left alone at the end.
  struct Call {
    std::size_t first = 0, count = 0;
  };
  std::vector<Call> calls;
  const std::size_t batch = files.size() == 1 ? 1 : static_cast<std::size_t>(args.batch);
  std::uintmax_t call_bytes = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(files[i], ec);  // unreadable: reported when sent
    const std::uintmax_t bytes = ec ? 0 : size;
    if (calls.empty() || calls.back().count == batch || call_bytes + bytes > kCallBytes) {
      calls.push_back({i, 0});
      call_bytes = 0;
    }
    ++calls.back().count;
    call_bytes += bytes;
  }

  auto stub = MakeStub(global);
  std::vector<Outcome> outcomes(files.size());
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::mutex print_mu;
  const bool progress = !global.json && isatty(STDERR_FILENO);
  auto worker = [&] {
    InputBuffer buffer;  // this job's, for every file it sends
    for (std::size_t c = next++; c < calls.size(); c = next++) {
      const std::size_t first = calls[c].first, count = calls[c].count;
      if (batch == 1) {
        outcomes[first] = UploadOne(*stub, files[first], tags, args.name, global, buffer);
      } else {
        UploadBatch(*stub, files, first, count, tags, global, buffer, outcomes);
      }
      const std::size_t n = done += count;
      std::lock_guard<std::mutex> lock(print_mu);
      for (std::size_t i = first; i < first + count; ++i) {
        if (!global.json && outcomes[i].status == "error") {
          if (progress) std::fprintf(stderr, "\r\033[K");
          std::fprintf(stderr, "%s: error: %s\n", outcomes[i].path.c_str(),
                       outcomes[i].error.c_str());
        }
      }
      if (progress) {
        const int width = 30;
        const int filled = static_cast<int>(width * n / files.size());
        std::fprintf(stderr, "\r[%s%s] %zu/%zu", std::string(filled, '#').c_str(),
                     std::string(width - filled, '.').c_str(), n, files.size());
        std::fflush(stderr);
      }
    }
  };
  const int threads = static_cast<int>(std::min<std::size_t>(args.jobs, calls.size()));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (progress) std::fprintf(stderr, "\r\033[K");

  int created = 0, exists = 0, failed = 0;
  for (const Outcome& o : outcomes) {
    if (o.status == "created") ++created;
    if (o.status == "exists") ++exists;
    if (o.status == "error") ++failed;
    if (global.json) {
      nlohmann::json j = {{"path", o.path},
                          {"id", o.id},
                          {"name", o.name},
                          {"status", o.status},
                          {"error", o.error}};
      std::printf("%s\n", j.dump().c_str());
    }
  }
  if (!global.json) {
    if (files.size() == 1 && outcomes[0].status != "error") {
      std::printf("%s %s\n", outcomes[0].status == "created" ? "stored" : "already stored:",
                  ClipLabel(outcomes[0].id, outcomes[0].name).c_str());
    }
    std::printf("%zu files: %d created, %d already stored, %d failed\n", files.size(), created,
                exists, failed);
  }
  return failed > 0 ? 1 : 0;
}

}  // namespace

void RegisterUploadCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<UploadArgs>();
  auto* cmd = app.add_subcommand("upload", "Upload BVH files or folders to the server");
  cmd->add_option("paths", args->paths, "BVH files or folders")->required();
  cmd->add_flag("-r,--recursive", args->recursive, "Descend into subfolders");
  cmd->add_option("--tag", args->tags, "Tag K=V for every uploaded clip (repeatable)");
  cmd->add_option("-j,--jobs", args->jobs, "Parallel uploads (default 4)");
  cmd->add_option("--name", args->name,
                  "Name of the clip, for a single file (default: its file name); unique");
  cmd->add_option("--batch", args->batch,
                  "Files per UploadClips call (default 64, and at most 32 MiB of files past the "
                  "first; 1: one UploadClip per file)");
  cmd->callback([args, &global] { global.exit_code = RunUpload(*args, global); });
}

}  // namespace motiondb::cli
