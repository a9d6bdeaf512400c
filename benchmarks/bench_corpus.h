// Finding and loading the shared corpus for benchmarks ($MOTIONDB_CORPUS or ../shared/corpus).
#pragma once

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace motiondb::bench {

inline std::filesystem::path CorpusDir() {
  const char* env = std::getenv("MOTIONDB_CORPUS");
  std::filesystem::path dir = (env && *env) ? env : MOTIONDB_DEFAULT_CORPUS_DIR;
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir : std::filesystem::path();
}

inline std::vector<std::filesystem::path> CorpusFiles(const std::string& subdir) {
  std::vector<std::filesystem::path> out;
  const auto root = CorpusDir();
  if (root.empty()) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root / subdir)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

inline std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace motiondb::bench
