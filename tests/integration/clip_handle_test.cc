// Clip handles (server/clip_handle.h) through a real motiondbd: naming clips by id, id prefix
// and name in every RPC that takes one, through the API and the CLI; unique names; delete of a
// blend's parent; a stored blend's tags and default name. Runs on SQLite, and on PostgreSQL
// under scripts/with-postgres.sh.
#include <nlohmann/json.hpp>

#include "tests/integration/rel_support.h"

namespace motiondb::testing {
namespace {

using nlohmann::json;
using C = grpc::StatusCode;

class ClipHandle : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(daemon_.Start());
    rpc_ = std::make_unique<Rpc>(daemon_.address());
    walk_text_ = ReadFile(TestDataDir() / "server/chain_walk.bvh");
    sway_text_ = ReadFile(TestDataDir() / "server/chain_sway.bvh");
    walk_ = Put("walk", walk_text_, {{"project", "demo"}, {"take", "1"}});
    sway_ = Put("sway", sway_text_, {{"project", "other"}, {"scene", "s"}});
    ASSERT_EQ(walk_.size(), 64u);
    ASSERT_EQ(sway_.size(), 64u);
  }

  std::string Put(const std::string& name, const std::string& bytes,
                  const std::map<std::string, std::string>& tags = {}) {
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::UploadClipResponse resp;
    auto writer = rpc_->stub().UploadClip(&ctx, &resp);
    v1::UploadClipRequest header;
    header.mutable_header()->set_name(name);
    for (const auto& [k, v] : tags) (*header.mutable_header()->mutable_tags())[k] = v;
    writer->Write(header);
    v1::UploadClipRequest chunk;
    chunk.set_chunk(bytes);
    writer->Write(chunk);
    writer->WritesDone();
    last_upload_ = writer->Finish();
    return resp.id();
  }

  grpc::Status Get(const std::string& handle, v1::GetClipResponse* out = nullptr) {
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::GetClipRequest req;
    req.set_id(handle);
    v1::GetClipResponse ignored;
    return rpc_->stub().GetClip(&ctx, req, out ? out : &ignored);
  }

  grpc::Status Blend(const std::function<void(v1::BlendRequest&)>& edit, v1::BlendResponse* out) {
    v1::BlendRequest req;
    req.set_clip_a_id("walk");
    req.set_clip_b_id("sway");
    req.set_cut_a(6);
    req.set_cut_b(2);
    req.set_before(2);
    req.set_after(2);
    req.set_omit_bvh(true);
    edit(req);
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    return rpc_->stub().Blend(&ctx, req, out);
  }

  grpc::Status Delete(const std::string& handle, bool force) {
    grpc::ClientContext ctx;
    Rpc::SetTimeout(ctx, std::chrono::seconds(30));
    v1::DeleteClipRequest req;
    req.set_id(handle);
    req.set_force(force);
    v1::DeleteClipResponse resp;
    return rpc_->stub().DeleteClip(&ctx, req, &resp);
  }

  CliResult Cli(std::vector<std::string> args) {
    return RunCli(daemon_.address(), args, dir_.path());
  }
  json CliJson(std::vector<std::string> args) {
    args.insert(args.begin(), "--json");
    CliResult r = Cli(args);
    EXPECT_EQ(r.exit_code, 0) << args[1] << ": " << r.err;
    return r.exit_code == 0 ? json::parse(r.out) : json();
  }

  TempDir dir_{"clip_handle"};
  Daemon daemon_{dir_.path() / "db.sqlite", dir_.path() / "daemon.log"};
  std::unique_ptr<Rpc> rpc_;
  std::string walk_text_, sway_text_, walk_, sway_;
  grpc::Status last_upload_;
};

TEST_F(ClipHandle, EveryFormNamesTheClip) {
  std::string upper = walk_;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const std::string& handle :
       {walk_, walk_.substr(0, 12), walk_.substr(0, 6), std::string("walk"), upper}) {
    v1::GetClipResponse resp;
    const grpc::Status s = Get(handle, &resp);
    ASSERT_TRUE(s.ok()) << handle << ": " << Describe(s);
    EXPECT_EQ(resp.clip().id(), walk_) << handle;
    EXPECT_EQ(resp.clip().name(), "walk") << handle;
  }
  // RecommendEdits, FindSimilar, DownloadClip and Blend take handles too.
  {
    grpc::ClientContext ctx;
    v1::RecommendEditsRequest req;
    req.set_id(walk_.substr(0, 8));
    v1::RecommendEditsResponse resp;
    ASSERT_TRUE(rpc_->stub().RecommendEdits(&ctx, req, &resp).ok());
    EXPECT_EQ(resp.clip().id(), walk_);
  }
  {
    grpc::ClientContext ctx;
    v1::FindSimilarRequest req;
    req.set_clip_id("sway");
    v1::FindSimilarResponse resp;
    const grpc::Status s = rpc_->stub().FindSimilar(&ctx, req, &resp);
    ASSERT_TRUE(s.ok()) << Describe(s);
    EXPECT_EQ(resp.query(), sway_);
    for (const auto& r : resp.results()) EXPECT_NE(r.clip().id(), sway_);
  }
  std::string bytes;
  ASSERT_TRUE(rpc_->Download("walk", &bytes).ok());
  EXPECT_EQ(bytes, walk_text_);
  v1::BlendResponse blended;
  const grpc::Status b = Blend([&](auto& r) { r.set_clip_a_id(walk_.substr(0, 10)); }, &blended);
  ASSERT_TRUE(b.ok()) << Describe(b);
  EXPECT_EQ(blended.clip_a().id(), walk_);
  EXPECT_EQ(blended.clip_a().name(), "walk");
  EXPECT_EQ(blended.clip_b().id(), sway_);
  EXPECT_EQ(blended.clip_b().name(), "sway");
}

TEST_F(ClipHandle, UnknownShortAndEmptyHandlesAreRefused) {
  const grpc::Status unknown = Get("no-such-clip");
  EXPECT_EQ(unknown.error_code(), C::NOT_FOUND);
  EXPECT_NE(unknown.error_message().find("no clip has the name or id prefix \"no-such-clip\""),
            std::string::npos)
      << unknown.error_message();
  // Five hex digits are too few for a prefix: a name only, and the message says so.
  const grpc::Status short_prefix = Get(walk_.substr(0, 5));
  EXPECT_EQ(short_prefix.error_code(), C::NOT_FOUND);
  EXPECT_NE(short_prefix.error_message().find("at least 6 hex digits"), std::string::npos)
      << short_prefix.error_message();
  const grpc::Status empty = Get("");
  EXPECT_EQ(empty.error_code(), C::INVALID_ARGUMENT);
  EXPECT_NE(empty.error_message().find("a clip handle is required"), std::string::npos);
  const grpc::Status nul = Get(std::string("wa\0lk", 5));
  EXPECT_EQ(nul.error_code(), C::INVALID_ARGUMENT);
}

TEST_F(ClipHandle, AnAmbiguousHandleListsTheCandidates) {
  // A clip named like the first 8 digits of another's id: that handle matches both.
  const std::string handle = walk_.substr(0, 8);
  const std::string other = Put(handle, BvhVariant(walk_text_, 1));
  ASSERT_TRUE(last_upload_.ok()) << Describe(last_upload_);
  const grpc::Status s = Get(handle);
  EXPECT_EQ(s.error_code(), C::FAILED_PRECONDITION);
  const std::string& m = s.error_message();
  EXPECT_NE(m.find("is ambiguous, 2 clips match"), std::string::npos) << m;
  EXPECT_NE(m.find(walk_.substr(0, 12) + " (walk)"), std::string::npos) << m;
  EXPECT_NE(m.find(other.substr(0, 12) + " (" + handle + ")"), std::string::npos) << m;
  // A longer prefix resolves it.
  v1::GetClipResponse resp;
  ASSERT_TRUE(Get(walk_.substr(0, 12), &resp).ok());
  EXPECT_EQ(resp.clip().id(), walk_);
}

TEST_F(ClipHandle, NamesAreUnique) {
  // Other bytes under a stored name: refused, nothing stored.
  Put("walk", BvhVariant(walk_text_, 1));
  EXPECT_EQ(last_upload_.error_code(), C::ALREADY_EXISTS);
  EXPECT_NE(last_upload_.error_message().find("a clip named \"walk\" is already stored (" +
                                              walk_.substr(0, 12) + ")"),
            std::string::npos)
      << last_upload_.error_message();
  EXPECT_EQ(rpc_->ClipCount(), 2);
  // The same bytes under their own name again: no change.
  EXPECT_EQ(Put("walk", walk_text_), walk_);
  EXPECT_TRUE(last_upload_.ok()) << Describe(last_upload_);
  // In one UploadClips call: the second clip of a name is refused, the rest stored.
  grpc::ClientContext ctx;
  Rpc::SetTimeout(ctx, std::chrono::seconds(30));
  auto stream = rpc_->stub().UploadClips(&ctx);
  const std::vector<std::pair<std::string, std::string>> batch = {
      {"one", BvhVariant(walk_text_, 2)},
      {"one", BvhVariant(walk_text_, 3)},
      {"sway", BvhVariant(sway_text_, 1)},
      {"two", BvhVariant(walk_text_, 4)}};
  for (const auto& [name, bytes] : batch) {
    v1::UploadClipsRequest h;
    h.mutable_header()->set_name(name);
    stream->Write(h);
    v1::UploadClipsRequest c;
    c.set_chunk(bytes);
    stream->Write(c);
  }
  stream->WritesDone();
  std::vector<v1::UploadClipsResponse> answers;
  v1::UploadClipsResponse r;
  while (stream->Read(&r)) answers.push_back(r);
  ASSERT_TRUE(stream->Finish().ok());
  ASSERT_EQ(answers.size(), 4u);
  EXPECT_FALSE(answers[0].has_error());
  EXPECT_EQ(answers[1].error().code(), static_cast<int>(C::ALREADY_EXISTS));
  EXPECT_EQ(answers[2].error().code(), static_cast<int>(C::ALREADY_EXISTS));
  EXPECT_FALSE(answers[3].has_error());
  EXPECT_EQ(rpc_->ClipCount(), 4);
}

TEST_F(ClipHandle, StoredBlendsCarryTheirParentsTagsAndUniqueDefaultNames) {
  v1::BlendResponse first;
  ASSERT_TRUE(Blend(
                  [](auto& r) {
                    r.set_store(true);
                    (*r.mutable_tags())["take"] = "7";
                  },
                  &first)
                  .ok());
  v1::GetClipResponse stored;
  ASSERT_TRUE(Get(first.stored_clip_id(), &stored).ok());
  EXPECT_EQ(stored.clip().name(), "blend(walk,sway)");
  const std::map<std::string, std::string> tags(stored.clip().tags().begin(),
                                                stored.clip().tags().end());
  // A's tags, B's for keys A lacks, the request's over both.
  EXPECT_EQ(tags, (std::map<std::string, std::string>{
                      {"project", "demo"}, {"scene", "s"}, {"take", "7"}}));
  // Another blend of the same parents: the default name gets a suffix; no parent tags.
  v1::BlendResponse second;
  ASSERT_TRUE(Blend(
                  [](auto& r) {
                    r.set_cut_a(7);
                    r.set_store(true);
                    r.set_no_parent_tags(true);
                  },
                  &second)
                  .ok());
  ASSERT_TRUE(Get(second.stored_clip_id(), &stored).ok());
  EXPECT_EQ(stored.clip().name(), "blend(walk,sway) (2)");
  EXPECT_TRUE(stored.clip().tags().empty());
  // An explicit name another clip holds is refused.
  v1::BlendResponse third;
  const grpc::Status taken = Blend(
      [](auto& r) {
        r.set_cut_a(8);
        r.set_store(true);
        r.set_store_name("walk");
      },
      &third);
  EXPECT_EQ(taken.error_code(), C::ALREADY_EXISTS) << Describe(taken);
}

TEST_F(ClipHandle, DeletingABlendsParentNeedsForce) {
  v1::BlendResponse blended;
  ASSERT_TRUE(Blend(
                  [](auto& r) {
                    r.set_store(true);
                    r.set_store_name("walk-sway");
                  },
                  &blended)
                  .ok());
  const grpc::Status refused = Delete("walk", false);
  EXPECT_EQ(refused.error_code(), C::FAILED_PRECONDITION);
  EXPECT_NE(refused.error_message().find(blended.stored_clip_id().substr(0, 12) + " (walk-sway)"),
            std::string::npos)
      << refused.error_message();
  EXPECT_EQ(rpc_->ClipCount(), 3);
  // The CLI says the same and exits 2; --force deletes, the blend stays.
  CliResult cli = Cli({"delete", "walk"});
  EXPECT_EQ(cli.exit_code, 2);
  EXPECT_NE(cli.err.find("error: FAILED_PRECONDITION: clip " + walk_.substr(0, 12) +
                         " is a parent of stored blends: "),
            std::string::npos)
      << cli.err;
  json deleted = CliJson({"delete", "--force", "walk"});
  EXPECT_EQ(deleted["id"], walk_);
  EXPECT_EQ(deleted["name"], "walk");
  EXPECT_EQ(Get("walk").error_code(), C::NOT_FOUND);
  v1::GetClipResponse child;
  ASSERT_TRUE(Get("walk-sway", &child).ok());
  EXPECT_EQ(child.clip().provenance().parent_ids(0), walk_);
  // A clip no blend was made from is deleted without force.
  EXPECT_TRUE(Delete(blended.stored_clip_id().substr(0, 12), false).ok());
}

TEST_F(ClipHandle, TheCliTakesHandlesAndShowsShortIdsAndNames) {
  json shown = CliJson({"show", "walk"});
  EXPECT_EQ(shown["clip"]["id"], walk_);
  EXPECT_EQ(shown["signature"]["tree_depth"], shown["signature"]["height"]);
  EXPECT_GT(shown["signature"]["character_height"].get<double>(), 0);
  CliResult human = Cli({"show", walk_.substr(0, 7)});
  ASSERT_EQ(human.exit_code, 0) << human.err;
  EXPECT_NE(human.out.find(walk_.substr(0, 12) + " walk"), std::string::npos) << human.out;
  EXPECT_NE(human.out.find("joint tree depth:"), std::string::npos) << human.out;
  EXPECT_NE(human.out.find("character height:"), std::string::npos) << human.out;
  EXPECT_EQ(human.out.find("ENERGY_MODE_"), std::string::npos) << human.out;
  EXPECT_EQ(human.out.find("NORMALIZATION_"), std::string::npos) << human.out;
  CliResult list = Cli({"list"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_NE(list.out.find(walk_.substr(0, 12) + "  walk"), std::string::npos) << list.out;
  EXPECT_EQ(list.out.find(walk_), std::string::npos) << "full ids in human output";
  json sim = CliJson({"similar", "sway"});
  EXPECT_EQ(sim["query"], sway_);
  // upload --name for one file; refused for a folder.
  json up = CliJson(
      {"upload", "--name", "walk-again", (TestDataDir() / "server/two_joint_other.bvh").string()});
  EXPECT_EQ(up["name"], "walk-again");
  EXPECT_EQ(up["status"], "created");
  CliResult folder = Cli({"upload", "--name", "x", (TestDataDir() / "server").string()});
  EXPECT_EQ(folder.exit_code, 2);
  EXPECT_NE(folder.err.find("--name names a single file"), std::string::npos) << folder.err;
  // blend and download by name.
  json blended = CliJson({"blend", "walk", "sway", "--cut-a", "6", "--cut-b", "2", "--before", "2",
                          "--after", "2", "-o", (dir_.path() / "b.bvh").string()});
  EXPECT_EQ(blended["a_id"], walk_);
  EXPECT_EQ(blended["b"], sway_.substr(0, 12) + " sway");
  json dl = CliJson({"download", "sway", "-o", (dir_.path() / "s.bvh").string()});
  EXPECT_EQ(dl["id"], sway_);
  EXPECT_EQ(ReadFile(dir_.path() / "s.bvh"), sway_text_);
}

TEST(ClipHandleCli, ServerAddressesAndConnectionFailures) {
  TempDir dir("cli_address");
  // A host without a port is motiondbd's port, not 443.
  CliResult h =
      RunCli("", {"--json", "--server", "localhost", "health", "--timeout", "0.2"}, dir.path());
  ASSERT_FALSE(h.out.empty()) << h.err;
  EXPECT_EQ(json::parse(h.out)["server"], "localhost:50051");
  // A URL is refused with a hint, before any call.
  CliResult url = RunCli("", {"--server", "http://127.0.0.1:50051", "stats"}, dir.path());
  EXPECT_EQ(url.exit_code, 2);
  EXPECT_NE(url.err.find("motiondbd speaks gRPC, not a URL; give HOST:PORT"), std::string::npos)
      << url.err;
  // Nothing listening: say what to do.
  CliResult down = RunCli("", {"--server", "127.0.0.1:1", "stats"}, dir.path());
  EXPECT_EQ(down.exit_code, 1);
  EXPECT_NE(down.err.find("is motiondbd running on 127.0.0.1:1?"), std::string::npos) << down.err;
}

TEST(ClipHandleCli, EveryCommandsHelpPointsToItsJsonFields) {
  TempDir dir("cli_help");
  for (const char* cmd : {"analyze", "blend", "upload", "list", "show", "delete", "download",
                          "stats", "similar", "recommend", "health"}) {
    CliResult r = RunCli("", {cmd, "--help"}, dir.path());
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_NE(r.out.find("--json"), std::string::npos) << cmd << ":\n" << r.out;
    EXPECT_NE(r.out.find("--json (a global flag"), std::string::npos) << cmd << ":\n" << r.out;
  }
}

}  // namespace
}  // namespace motiondb::testing
