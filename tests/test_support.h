// Helpers shared by every test binary: where the corpus and fixtures are, and how to skip.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

namespace motiondb::testing {

// The shared corpus (../shared/corpus beside the project, or $MOTIONDB_CORPUS), or an empty
// path when it is not there.
std::filesystem::path CorpusDir();
// tests/data in the source tree.
std::filesystem::path TestDataDir();
// build/bin, where motiondbd and motiondb are.
std::filesystem::path BinDir();
// Every *.bvh under the corpus, sorted; empty when the corpus is absent.
std::vector<std::filesystem::path> CorpusFiles(const std::string& subdir = "");
// How many BVH files the corpus's MANIFEST.tsv lists (its data rows; 0 when absent): tests
// that walk the whole corpus check they saw that many, whatever the corpus has grown to.
std::size_t CorpusManifestCount();
// The whole file as bytes.
std::string ReadFile(const std::filesystem::path& path);
// True when MOTIONDB_REQUIRE_TOOLS=1 (.ci/run sets it): a test whose corpus or external tool
// (openssl, sqlite3, nginx, python3, ...) is missing then fails instead of skipping, so that a
// package scripts/install-deps.sh forgot cannot hide behind a skipped test.
bool MissingToolsAreFailures();

}  // namespace motiondb::testing

// Skips the current test with `message` (a stream expression) because something it needs is not
// on this machine, or fails it when MissingToolsAreFailures().
#define MOTIONDB_SKIP_MISSING(message)                                               \
  do {                                                                               \
    if (::motiondb::testing::MissingToolsAreFailures())                              \
      FAIL() << message << " (MOTIONDB_REQUIRE_TOOLS=1: missing is a failure here)"; \
    GTEST_SKIP() << message;                                                         \
  } while (0)

// Skip the current test, saying why, when the shared corpus is absent.
#define MOTIONDB_REQUIRE_CORPUS()                                    \
  do {                                                               \
    if (::motiondb::testing::CorpusDir().empty())                    \
      MOTIONDB_SKIP_MISSING(                                         \
          "shared corpus not found (looked in ../shared/corpus and " \
          "$MOTIONDB_CORPUS); this test needs the real BVH clips");  \
  } while (0)
