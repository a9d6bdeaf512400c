// Writes seed inputs for request_fuzzer (request_framing.h) into OUT_DIR: for each BVH file
// given, an upload (header + chunks) and a FindSimilar-by-bytes query; plus Blend and
// FindSimilar-by-id requests on the preloaded clips "@0".."@3".
//   make_request_seeds OUT_DIR FILE.bvh...
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "fuzz/request_framing.h"
#include "motiondb/v1/motiondb.pb.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = ::motiondb::v1;
using motiondb::fuzz::Rpc;

constexpr std::size_t kChunk = 60000;  // under request_framing's 64 KiB frame limit

bool Write(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  return static_cast<bool>(out);
}

std::string Tagged(Rpc rpc, const std::string& body) {
  return std::string(1, static_cast<char>(rpc)) + body;
}

std::string UploadSeed(const std::string& name, const std::string& bvh, int variant) {
  std::string out(1, static_cast<char>(Rpc::kUpload));
  v1::UploadClipRequest header;
  header.mutable_header()->set_name(name);
  (*header.mutable_header()->mutable_tags())["source"] = "seed";
  if (variant % 2 == 1) {
    auto* s = header.mutable_header()->mutable_settings();
    s->set_energy_mode(v1::ENERGY_MODE_EULER);
    s->set_clusters(3);
  }
  motiondb::fuzz::AppendFrame(out, header.SerializeAsString());
  for (std::size_t off = 0; off < bvh.size(); off += kChunk) {
    v1::UploadClipRequest chunk;
    chunk.set_chunk(bvh.substr(off, kChunk));
    motiondb::fuzz::AppendFrame(out, chunk.SerializeAsString());
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR FILE.bvh...\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  fs::create_directories(out);
  int n = 0;
  bool ok = true;
  for (int i = 2; i < argc; ++i) {
    std::ifstream in(argv[i], std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    const std::string bvh = s.str();
    const std::string name = fs::path(argv[i]).filename().string();
    ok &= Write(out / ("upload_" + std::to_string(n) + ".bin"), UploadSeed(name, bvh, n));
    v1::FindSimilarRequest q;
    q.set_bvh(bvh);
    q.set_limit(1 + n % 20);
    q.set_rule(n % 2 ? v1::SIMILARITY_RULE_JOINTS : v1::SIMILARITY_RULE_UNSPECIFIED);
    ok &= Write(out / ("similar_bvh_" + std::to_string(n) + ".bin"),
                Tagged(Rpc::kFindSimilar, q.SerializeAsString()));
    ++n;
  }
  for (int a = 0; a < 4; ++a) {
    for (int b = 0; b < 4; ++b) {
      v1::BlendRequest r;
      r.set_clip_a_id("@" + std::to_string(a));
      r.set_clip_b_id("@" + std::to_string(b));
      r.set_cut_a(1 + a);
      r.set_cut_b(1 + b);
      r.set_before(1 + (a + b) % 3);
      r.set_after(1 + (a * b) % 3);
      r.set_no_align((a + b) % 2 == 1);
      r.set_store(a == b);
      r.set_omit_bvh(a > b);
      if (a == 1) r.set_store_name("seed blend");
      ok &= Write(out / ("blend_" + std::to_string(a) + std::to_string(b) + ".bin"),
                  Tagged(Rpc::kBlend, r.SerializeAsString()));
    }
    v1::FindSimilarRequest q;
    q.set_clip_id("@" + std::to_string(a));
    q.set_limit(a * 3);
    ok &= Write(out / ("similar_id_" + std::to_string(a) + ".bin"),
                Tagged(Rpc::kFindSimilar, q.SerializeAsString()));
  }
  std::printf("make_request_seeds: %d files -> %s\n", n, out.c_str());
  return ok ? 0 : 1;
}
