// The Blend RPC handler path (server/blend_handler.cc) on two stored 10,000-frame, 65-joint
// clips (LongClip of the Mixamo corpus clip): a real MotionDbService on SQLite in a temporary
// directory, called through an in-process gRPC channel, omit_bvh set (writing 10,000 frames of
// BVH text is a separate cost, measured as blend_rpc/with_bvh). Each iteration is one Blend
// call, so the figure includes request decoding, the clip cache's existence checks, the blend,
// the quality figures and the call log line (to a null sink). The first call, which decodes
// both clips from SQLite, is reported as the counter first_call_ms.
#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/sinks/null_sink.h>
#include <unistd.h>

#include <chrono>

#include "benchmarks/bench_corpus.h"
#include "engine/bvh_writer.h"
#include "engine/signature.h"
#include "server/service_impl.h"
#include "storage/sqlite/sqlite_repository.h"

namespace motiondb::bench {
namespace {

namespace fs = std::filesystem;
namespace v1 = ::motiondb::v1;

struct Harness {
  fs::path dir;
  std::unique_ptr<Repository> repo;
  std::unique_ptr<server::Log> log;
  std::unique_ptr<server::MotionDbService> service;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<v1::MotionDb::Stub> stub;
  std::string a_id, b_id;
  ~Harness() {
    if (server) server->Shutdown();
    server.reset();
    service.reset();
    repo.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

[[noreturn]] void Fail(const std::string& m) {
  std::fprintf(stderr, "blend_server_benchmark: %s\n", m.c_str());
  std::exit(1);
}

std::string Store(Repository& repo, Clip clip, const std::string& name) {
  NewClip c;
  c.name = name;
  c.source = WriteBvh(clip);
  auto sig = Analyze(clip);
  if (!sig.ok()) Fail(sig.status().ToString());
  c.signature = std::move(sig).value();
  c.clip = std::move(clip);
  auto put = repo.PutClip(c);
  if (!put.ok()) Fail(put.status().ToString());
  return put->id;
}

// One harness per process, built on first use (the stored clips take a few seconds).
std::unique_ptr<Harness> MakeHarness() {
  auto hp = std::make_unique<Harness>();
  Harness& h = *hp;
  h.dir = fs::temp_directory_path() / ("motiondb_blend_bench_" + std::to_string(getpid()));
  fs::create_directories(h.dir);
  SqliteOptions o;
  o.path = (h.dir / "db.sqlite").string();
  auto repo = SqliteRepository::Open(o);
  if (!repo.ok()) Fail(repo.status().ToString());
  h.repo = std::move(repo).value();
  const Clip src = LoadCorpusClip(kSixtyJointClip);
  h.a_id = Store(*h.repo, LongClip(src, 10000, 0), "long_a");
  h.b_id = Store(*h.repo, LongClip(src, 10000, 100), "long_b");
  auto sink = std::make_shared<spdlog::sinks::null_sink_mt>();
  h.log = std::make_unique<server::Log>(std::make_shared<spdlog::logger>("bench", sink), false);
  h.service = std::make_unique<server::MotionDbService>(*h.repo, *h.log, server::ServiceLimits{});
  grpc::ServerBuilder builder;
  builder.RegisterService(h.service.get());
  h.server = builder.BuildAndStart();
  if (!h.server) Fail("could not start the in-process server");
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  h.stub = v1::MotionDb::NewStub(h.server->InProcessChannel(args));
  return hp;
}

Harness& Get() {
  static const std::unique_ptr<Harness> h = MakeHarness();
  return *h;
}

v1::BlendRequest Request(const Harness& h, bool omit_bvh) {
  v1::BlendRequest r;
  r.set_clip_a_id(h.a_id);
  r.set_clip_b_id(h.b_id);
  r.set_cut_a(5000);
  r.set_cut_b(3000);
  r.set_before(30);
  r.set_after(30);
  r.set_omit_bvh(omit_bvh);
  return r;
}

bool CallBlend(Harness& h, const v1::BlendRequest& req, std::string* error) {
  grpc::ClientContext ctx;
  v1::BlendResponse resp;
  grpc::Status st = h.stub->Blend(&ctx, req, &resp);
  if (!st.ok()) *error = st.error_message();
  return st.ok();
}

void BlendRpc(benchmark::State& state) {
  Harness& h = Get();
  const v1::BlendRequest req = Request(h, state.range(0) == 0);
  std::string error;
  static double first_ms = -1;  // the cold call, once per process
  if (first_ms < 0) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!CallBlend(h, req, &error)) Fail(error);
    first_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  for (auto _ : state) {
    if (!CallBlend(h, req, &error)) {
      state.SkipWithError(error.c_str());
      return;
    }
  }
  state.counters["first_call_ms"] = first_ms;
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BlendRpc)
    ->Name("blend_rpc/omit_bvh")
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BlendRpc)
    ->Name("blend_rpc/with_bvh")
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace motiondb::bench

BENCHMARK_MAIN();
