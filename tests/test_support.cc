#include "tests/test_support.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace motiondb::testing {

std::filesystem::path CorpusDir() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("MOTIONDB_CORPUS"); env && *env) {
    dir = env;
  } else {
    dir = MOTIONDB_DEFAULT_CORPUS_DIR;
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return {};
  return std::filesystem::weakly_canonical(dir, ec);
}

bool MissingToolsAreFailures() {
  const char* env = std::getenv("MOTIONDB_REQUIRE_TOOLS");
  return env != nullptr && std::string(env) == "1";
}

std::filesystem::path TestDataDir() { return MOTIONDB_TEST_DATA_DIR; }

std::filesystem::path BinDir() { return MOTIONDB_BIN_DIR; }

std::vector<std::filesystem::path> CorpusFiles(const std::string& subdir) {
  std::vector<std::filesystem::path> out;
  const auto root = CorpusDir();
  if (root.empty()) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root / subdir)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::size_t CorpusManifestCount() {
  const auto root = CorpusDir();
  if (root.empty()) return 0;
  std::ifstream in(root / "MANIFEST.tsv");
  std::string line;
  std::size_t rows = 0;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      header = false;
      continue;
    }
    rows += !line.empty() && line.find(".bvh\t") != std::string::npos;
  }
  return rows;
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace motiondb::testing
