// libFuzzer target: the request decoding path of motiondbd. Bytes are parsed as motiondb.v1
// UploadClipRequest / BlendRequest / FindSimilarRequest messages (request_framing.h) and sent
// through a generated stub over an in-process channel to the real MotionDbService, backed by a
// real SqliteRepository in a temporary directory. Checks on every input:
//   - the answer is OK or a client error (INVALID_ARGUMENT, NOT_FOUND, RESOURCE_EXHAUSTED,
//     FAILED_PRECONDITION, OUT_OF_RANGE) with a message; INTERNAL, UNKNOWN, DATA_LOSS and
//     everything else is a server fault and traps;
//   - a failed call leaves the number of stored clips unchanged; an OK call that stored a new
//     clip is undone (DeleteClip) so the database stays the size it was at start-up.
// Start-up stores the BVH files of $MOTIONDB_FUZZ_PRELOAD_DIR (sorted by name; default
// tests/data/blend), which requests refer to as "@0", "@1", ...
#include <google/protobuf/stubs/logging.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/sinks/null_sink.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz/request_framing.h"
#include "server/logging.h"
#include "server/service_impl.h"
#include "storage/sqlite/sqlite_repository.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = ::motiondb::v1;
using namespace motiondb;
using motiondb::fuzz::Rpc;

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "request_fuzzer: %s\n", what.c_str());
  __builtin_trap();
}

// Everything the fuzzer keeps between inputs. Built once, never destroyed (libFuzzer exits
// the process; tearing gRPC down at exit only adds noise).
struct Harness {
  fs::path dir;
  std::unique_ptr<Repository> repo;
  std::unique_ptr<server::Log> log;
  std::unique_ptr<server::MotionDbService> service;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<v1::MotionDb::Stub> stub;
  std::vector<std::string> preload_ids;
  std::int64_t clips = 0;
};

Harness* harness = nullptr;

std::string ReadWhole(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::int64_t ClipCount() {
  auto stats = harness->repo->GetStats();
  if (!stats.ok()) Fail("GetStats: " + stats.status().ToString());
  return stats->clips;
}

grpc::Status Upload(const std::vector<v1::UploadClipRequest>& messages,
                    v1::UploadClipResponse* response) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto writer = harness->stub->UploadClip(&ctx, response);
  for (const auto& m : messages) {
    if (!writer->Write(m)) break;
  }
  writer->WritesDone();
  return writer->Finish();
}

void CheckStatus(const char* rpc, const grpc::Status& st) {
  if (st.ok()) return;
  switch (st.error_code()) {
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::NOT_FOUND:
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE:
      if (st.error_message().empty()) Fail(std::string(rpc) + ": client error without a message");
      return;
    default:
      Fail(std::string(rpc) + ": server fault " + std::to_string(st.error_code()) + ": " +
           st.error_message());
  }
}

// Removes a clip an OK call stored, so every input starts from the same database.
void Undo(const std::string& id, bool created) {
  if (!created || id.empty()) return;
  Status st = harness->repo->DeleteClip(id);
  if (!st.ok()) Fail("DeleteClip of a clip just stored: " + st.ToString());
}

std::string ResolveId(const std::string& id) {
  auto n = motiondb::fuzz::PreloadIndex(id);
  if (!n || *n >= static_cast<int>(harness->preload_ids.size())) return id;
  return harness->preload_ids[*n];
}

void Setup() {
  // Mutated bytes often fail to parse (invalid UTF-8 in a string field); protobuf would log
  // each one. The harness skips such inputs, so the log is noise.
  google::protobuf::SetLogHandler(nullptr);
  harness = new Harness;
  harness->dir =
      fs::temp_directory_path() / ("motiondb_request_fuzzer_" + std::to_string(getpid()));
  fs::remove_all(harness->dir);
  fs::create_directories(harness->dir);
  SqliteOptions opts;
  opts.path = (harness->dir / "db.sqlite").string();
  opts.synchronous = SqliteSynchronous::kOff;  // speed; durability is not under test here
  opts.reader_connections = 2;
  auto repo = SqliteRepository::Open(opts);
  if (!repo.ok()) Fail("open repository: " + repo.status().ToString());
  harness->repo = std::move(repo).value();
  auto sink = std::make_shared<spdlog::sinks::null_sink_mt>();
  harness->log =
      std::make_unique<server::Log>(std::make_shared<spdlog::logger>("fuzz", sink), false);
  server::ServiceLimits limits;
  limits.max_message_bytes = 4 << 20;
  limits.max_clip_bytes = 4 << 20;
  limits.max_frames = 100'000;
  harness->service =
      std::make_unique<server::MotionDbService>(*harness->repo, *harness->log, limits);
  grpc::ServerBuilder builder;
  builder.SetMaxReceiveMessageSize(8 << 20);
  builder.RegisterService(harness->service.get());
  harness->server = builder.BuildAndStart();
  if (!harness->server) Fail("could not start the in-process server");
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  harness->stub = v1::MotionDb::NewStub(harness->server->InProcessChannel(args));

  const char* env = std::getenv("MOTIONDB_FUZZ_PRELOAD_DIR");
  const fs::path preload = env && *env ? fs::path(env) : fs::path(MOTIONDB_FUZZ_DEFAULT_PRELOAD);
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(preload, ec)) {
    if (e.path().extension() == ".bvh") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    std::vector<v1::UploadClipRequest> msgs(2);
    msgs[0].mutable_header()->set_name(f.filename().string());
    msgs[1].set_chunk(ReadWhole(f));
    v1::UploadClipResponse resp;
    grpc::Status st = Upload(msgs, &resp);
    if (!st.ok()) {
      std::fprintf(stderr, "request_fuzzer: preload %s refused: %s\n", f.c_str(),
                   st.error_message().c_str());
      continue;
    }
    harness->preload_ids.push_back(resp.id());
  }
  harness->clips = ClipCount();
  std::fprintf(stderr, "request_fuzzer: %zu clips preloaded from %s\n", harness->preload_ids.size(),
               preload.c_str());
}

void FuzzUpload(std::string_view payload) {
  std::vector<v1::UploadClipRequest> msgs;
  for (std::string_view frame : motiondb::fuzz::SplitFrames(payload)) {
    v1::UploadClipRequest m;
    if (!m.ParseFromArray(frame.data(), static_cast<int>(frame.size()))) return;
    msgs.push_back(std::move(m));
  }
  v1::UploadClipResponse resp;
  grpc::Status st = Upload(msgs, &resp);
  CheckStatus("UploadClip", st);
  if (st.ok()) {
    if (resp.id().empty()) Fail("UploadClip: OK without an id");
    Undo(resp.id(), resp.created());
  }
}

void FuzzBlend(std::string_view payload) {
  v1::BlendRequest req;
  if (!req.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) return;
  req.set_clip_a_id(ResolveId(req.clip_a_id()));
  req.set_clip_b_id(ResolveId(req.clip_b_id()));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  v1::BlendResponse resp;
  grpc::Status st = harness->stub->Blend(&ctx, req, &resp);
  CheckStatus("Blend", st);
  if (st.ok()) {
    if (req.store() && resp.stored_clip_id().empty()) Fail("Blend: stored without an id");
    // created is false when the blend's bytes were already stored (say, equal to a preload).
    Undo(resp.stored_clip_id(), resp.created());
  }
}

void FuzzFindSimilar(std::string_view payload) {
  v1::FindSimilarRequest req;
  if (!req.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) return;
  if (req.query_case() == v1::FindSimilarRequest::kClipId) {
    req.set_clip_id(ResolveId(req.clip_id()));
  }
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  v1::FindSimilarResponse resp;
  grpc::Status st = harness->stub->FindSimilar(&ctx, req, &resp);
  CheckStatus("FindSimilar", st);
  if (st.ok() && resp.results_size() > std::max(1, req.limit() == 0 ? 10 : req.limit())) {
    Fail("FindSimilar: more results than the limit");
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  Setup();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string_view payload(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (static_cast<Rpc>(data[0] % 3)) {
    case Rpc::kUpload:
      FuzzUpload(payload);
      break;
    case Rpc::kBlend:
      FuzzBlend(payload);
      break;
    case Rpc::kFindSimilar:
      FuzzFindSimilar(payload);
      break;
  }
  const std::int64_t now = ClipCount();
  if (now != harness->clips) {
    Fail("stored clip count changed from " + std::to_string(harness->clips) + " to " +
         std::to_string(now));
  }
  return 0;
}
