// motiondb-bench upload (DIR... | --synthetic N --from FILE [--frames F]) [--streams S]
//                       [--repeat R] [--first-copy K] [--name-prefix P] [--batch B] [--json]
//
// The ingest benchmark: uploads clips with S parallel streams and prints clips/s, MB/s
// and the per-clip latency percentiles (p50, p99, max, in ms). --batch B (default 64): each
// stream sends B clips per UploadClips call (a clip's latency runs from the start of its
// sending to its answer, which comes after its group's commit); --batch 1: one UploadClip
// call per clip.
//   DIR...        every .bvh under the folders (recursively) or the files given; with
//                 --repeat R each file is sent R times, copy r > 0 translated (below).
//   --synthetic N N distinct small clips made from FILE (its first F frames, all if F = 0):
//                 clip i is FILE with the first channel of every frame row shifted by
//                 (i + 1) * 0.001 (the root moved by i + 1 thousandths of a unit along that
//                 axis), so every clip has its own content id and goes through the whole path.
//   --first-copy K adds K to every copy number, so a second run makes other clips.
// Clips are made on the fly (text edits, no per-clip parsing), so the client's own work stays
// small beside the server's. Every upload must succeed: exit 1 if any failed (the first error
// is printed). --json: one object {clips, bytes, seconds, clips_per_s, mb_per_s, streams,
// created, exists, failed, p50_ms, p99_ms, max_ms}.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>

#include "benchmarks/load/load_commands.h"
#include "client/input_file.h"
#include "client/rpc_batch_upload.h"
#include "client/rpc_client.h"

namespace motiondb::cli {
namespace {

namespace fs = std::filesystem;

struct BenchUploadArgs {
  std::vector<std::string> paths;
  long long synthetic = 0;
  std::string from;
  int frames = 0;
  int streams = 4;
  int repeat = 1;
  int batch = 64;
  std::string name_prefix = "bench";
  long long first_copy = 0;  // copy numbers start here (another run on the same database)
};

// A BVH text split so the first value of every frame row can be rewritten cheaply.
struct SplitClip {
  std::string name;
  std::string header;         // through the "Frame Time:" line (with the frame count rewritten)
  std::vector<double> first;  // each row's first value
  std::vector<std::string> rests;  // each row after its first value, with its line end
  std::size_t bytes = 0;           // size of the unshifted text
  std::string text;                // the file as read (copy 0 of a folder file is sent as it is)
};

// Splits at the MOTION section; keeps at most max_frames rows (0: all). False with *error.
bool Split(const std::string& text, int max_frames, SplitClip* out, std::string* error) {
  const std::size_t ft = text.find("Frame Time:");
  const std::size_t fr = text.find("Frames:");
  if (ft == std::string::npos || fr == std::string::npos || fr > ft) {
    *error = "no 'Frames:' and 'Frame Time:' lines";
    return false;
  }
  std::size_t pos = text.find('\n', ft);
  if (pos == std::string::npos) {
    *error = "no frame rows";
    return false;
  }
  ++pos;
  out->header = text.substr(0, fr);
  const std::string frame_time_line = text.substr(ft, pos - ft);
  while (pos < text.size() &&
         (max_frames == 0 || static_cast<int>(out->first.size()) < max_frames)) {
    std::size_t end = text.find('\n', pos);
    end = end == std::string::npos ? text.size() : end + 1;
    std::size_t b = pos;
    while (b < end && (text[b] == ' ' || text[b] == '\t')) ++b;
    std::size_t e = b;
    while (e < end && text[e] != ' ' && text[e] != '\t' && text[e] != '\r' && text[e] != '\n') ++e;
    if (e > b) {
      out->first.push_back(std::strtod(text.substr(b, e - b).c_str(), nullptr));
      out->rests.push_back(text.substr(e, end - e));
    }
    pos = end;
  }
  if (out->first.empty()) {
    *error = "no frame rows";
    return false;
  }
  std::string frames_line = "Frames: " + std::to_string(out->first.size());
  frames_line += frame_time_line.find('\r') != std::string::npos ? "\r\n" : "\n";
  out->header += frames_line + frame_time_line;
  out->bytes = out->header.size();
  for (std::size_t i = 0; i < out->rests.size(); ++i) out->bytes += out->rests[i].size() + 12;
  return true;
}

// The clip with every row's first value shifted by `shift`, printed at 10 significant digits,
// into *out (its buffer reused: a new one per clip costs the client page faults).
void Render(const SplitClip& c, double shift, std::string* out) {
  std::string& s = *out;
  s.clear();
  s.reserve(c.bytes + c.first.size() * 12);
  s += c.header;
  char buf[40];
  for (std::size_t i = 0; i < c.first.size(); ++i) {
    const int n = std::snprintf(buf, sizeof buf, "%.10g", c.first[i] + shift);
    s.append(buf, n);
    s += c.rests[i];
  }
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5));
  return v[k];
}

int RunBenchUpload(const BenchUploadArgs& args, const GlobalOptions& global) {
  if (args.streams < 1 || args.streams > 256) return ReportUsageError("--streams must be 1..256");
  if (args.repeat < 1) return ReportUsageError("--repeat must be >= 1");
  if (args.batch < 1 || args.batch > 100000) return ReportUsageError("--batch must be 1..100000");
  if (args.frames < 0) return ReportUsageError("--frames must be >= 0");
  const bool synthetic = args.synthetic > 0;
  if (synthetic == !args.paths.empty()) {
    return ReportUsageError("give either folders/files or --synthetic N --from FILE");
  }
  if (synthetic && args.from.empty()) return ReportUsageError("--synthetic needs --from FILE");

  std::vector<SplitClip> sources;
  std::vector<fs::path> files;
  if (synthetic) {
    files.emplace_back(args.from);
  } else {
    for (const auto& p : args.paths) {
      std::error_code ec;
      if (fs::is_directory(p, ec)) {
        std::vector<fs::path> found;
        for (const auto& e : fs::recursive_directory_iterator(p, ec)) {
          if (e.is_regular_file() && e.path().extension() == ".bvh") found.push_back(e.path());
        }
        std::sort(found.begin(), found.end());
        files.insert(files.end(), found.begin(), found.end());
      } else {
        files.emplace_back(p);
      }
    }
  }
  if (files.empty()) return ReportUsageError("no .bvh files found");
  for (const auto& f : files) {
    std::string text, error;
    if (!ReadInputFile(f.string(), &text, &error)) return ReportUsageError(error);
    SplitClip c;
    if (!Split(text, synthetic ? args.frames : 0, &c, &error)) {
      return ReportUsageError(f.string() + ": " + error);
    }
    c.name = f.filename().string();
    if (!synthetic) c.text = std::move(text);
    sources.push_back(std::move(c));
  }
  // Upload k: source k % sources, copy k / sources (copy 0 of a folder file is sent as read).
  const long long total =
      synthetic ? args.synthetic : static_cast<long long>(sources.size()) * args.repeat;

  auto stub = MakeStub(global);
  std::atomic<long long> next{0};
  std::atomic<long long> bytes{0}, created{0}, exists{0}, failed{0};
  std::mutex mu;
  std::vector<double> latencies_ms;  // GUARDED_BY(mu)
  latencies_ms.reserve(static_cast<std::size_t>(total));
  std::string first_error;  // GUARDED_BY(mu)
  // Upload k's name and BVH text.
  auto make = [&](long long k, v1::UploadHeader* header, std::string* text) {
    const SplitClip& src = sources[static_cast<std::size_t>(k % sources.size())];
    const long long copy =
        args.first_copy + (synthetic ? k + 1 : k / static_cast<long long>(sources.size()));
    if (!synthetic && copy == 0) {
      *text = src.text;
    } else {
      Render(src, 0.001 * static_cast<double>(copy), text);
    }
    header->set_name(args.name_prefix + "-" + std::to_string(k) + "-" + src.name);
  };
  auto fail = [&](const std::string& what) {
    ++failed;
    std::lock_guard lock(mu);
    if (first_error.empty()) first_error = what;
  };
  const long long batch = args.batch;
  auto worker = [&] {
    std::vector<double> mine;
    std::string text;  // one clip's BVH text at a time, its buffer reused
    for (long long first = next.fetch_add(batch); first < total; first = next.fetch_add(batch)) {
      const long long count = std::min(batch, total - first);
      if (batch == 1) {
        v1::UploadHeader header;
        make(first, &header, &text);
        v1::UploadClipResponse response;
        const auto t0 = std::chrono::steady_clock::now();
        grpc::Status st = UploadClip(*stub, header, text, &response);
        mine.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        bytes += static_cast<long long>(text.size());
        if (!st.ok()) {
          fail(header.name() + ": " + DescribeRpcError(st, global));
        } else if (response.created()) {
          ++created;
        } else {
          ++exists;
        }
        continue;
      }
      // One UploadClips call for uploads first .. first + count - 1.
      std::mutex sent_mu;
      std::vector<std::chrono::steady_clock::time_point> sent_at;  // GUARDED_BY(sent_mu)
      sent_at.reserve(static_cast<std::size_t>(count));
      long long k = first, answers = 0;
      auto produce = [&](BatchClip* clip) {
        if (k >= first + count) return false;
        make(k++, &clip->header, &clip->bytes);
        bytes += static_cast<long long>(clip->bytes.size());
        std::lock_guard lock(sent_mu);
        sent_at.push_back(std::chrono::steady_clock::now());
        return true;
      };
      auto on_answer = [&](const v1::UploadClipsResponse& r) {
        const auto now = std::chrono::steady_clock::now();
        ++answers;
        {
          std::lock_guard lock(sent_mu);
          if (r.index() >= 0 && static_cast<std::size_t>(r.index()) < sent_at.size()) {
            mine.push_back(
                std::chrono::duration<double, std::milli>(now - sent_at[r.index()]).count());
          }
        }
        if (r.has_error()) {
          fail(r.name() + ": " +
               std::string(GrpcCodeName(static_cast<grpc::StatusCode>(r.error().code()))) + ": " +
               r.error().message());
        } else if (r.created()) {
          ++created;
        } else {
          ++exists;
        }
      };
      const grpc::Status st = UploadClipsCall(*stub, produce, on_answer);
      if (!st.ok() || answers < count) {
        for (long long m = answers; m < count; ++m) {
          fail("UploadClips: " +
               (st.ok() ? std::string("a clip got no answer") : DescribeRpcError(st, global)));
        }
      }
    }
    std::lock_guard lock(mu);
    latencies_ms.insert(latencies_ms.end(), mine.begin(), mine.end());
  };
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  const int threads =
      static_cast<int>(std::min<long long>(args.streams, (total + batch - 1) / batch));
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const double clips_per_s = static_cast<double>(total) / seconds;
  const double mb_per_s = static_cast<double>(bytes.load()) / seconds / 1e6;
  const double p50 = Percentile(latencies_ms, 0.50), p99 = Percentile(latencies_ms, 0.99);
  const double max =
      latencies_ms.empty() ? 0 : *std::max_element(latencies_ms.begin(), latencies_ms.end());
  if (global.json) {
    nlohmann::json j = {{"clips", total},
                        {"bytes", bytes.load()},
                        {"seconds", seconds},
                        {"clips_per_s", clips_per_s},
                        {"mb_per_s", mb_per_s},
                        {"streams", threads},
                        {"batch", batch},
                        {"created", created.load()},
                        {"exists", exists.load()},
                        {"failed", failed.load()},
                        {"p50_ms", p50},
                        {"p99_ms", p99},
                        {"max_ms", max}};
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "%lld clips, %.1f MB in %.2f s with %d streams, batch %lld: %.0f clips/s, %.1f MB/s; "
        "per clip "
        "p50 %.2f ms, p99 %.2f ms, max %.2f ms; %lld created, %lld already stored, %lld failed\n",
        total, static_cast<double>(bytes.load()) / 1e6, seconds, threads, batch, clips_per_s,
        mb_per_s, p50, p99, max, created.load(), exists.load(), failed.load());
  }
  if (failed > 0) {
    std::fprintf(stderr, "error: %lld uploads failed; first: %s\n", failed.load(),
                 first_error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

void RegisterBenchUploadCommand(CLI::App& app, GlobalOptions& global) {
  auto args = std::make_shared<BenchUploadArgs>();
  auto* cmd = app.add_subcommand(
      "upload", "Ingest benchmark: upload a corpus or N synthetic clips, print clips/s, MB/s");
  cmd->add_option("paths", args->paths, "BVH files or folders (recursive)");
  cmd->add_option("--synthetic", args->synthetic, "Upload N distinct clips made from --from");
  cmd->add_option("--from", args->from, "The BVH file synthetic clips are made from");
  cmd->add_option("--frames", args->frames, "Keep the first F frames of --from (0: all)");
  cmd->add_option("-s,--streams", args->streams, "Parallel upload streams (default 4)");
  cmd->add_option("--repeat", args->repeat, "Send each file R times, as distinct copies");
  cmd->add_option("--batch", args->batch,
                  "Clips per UploadClips call (default 64; 1: one UploadClip call per clip)");
  cmd->add_option("--name-prefix", args->name_prefix, "Clip names are PREFIX-k-FILE");
  cmd->add_option("--first-copy", args->first_copy,
                  "Start copy numbers (shifts) at K, for distinct clips in another run");
  cmd->callback([args, &global] { global.exit_code = RunBenchUpload(*args, global); });
}

}  // namespace motiondb::cli
