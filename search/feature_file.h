// The exact ranking features of every clip in a candidate index (ann_index.h), by label, in a
// flat file beside the database: a query's exact re-rank reads its 30 rows (1,664 bytes each at
// 208 features) in one batch (batch_reader.h) instead of two SQLite B-tree descents and a blob
// decode a row, and the daemon's memory does not grow by the 1.6 GB the rows take at a million
// clips (they live
// in the OS page cache, shared and reclaimable).
//
// Rows changed after the file was written (CatchUp: uploads, deletes, stored blends) are kept
// in memory beside it until Save writes a new file (temporary name, then rename), so the file
// this process reads is never written in place and another process reading the same file is
// not disturbed.
//
// Layout: a 32-byte header (magic, format, width, row count, the index's token), then
// rows x width doubles. Not thread-safe by itself: the owner (AnnIndex) calls Set, SaveTo and
// CommitCopy under its exclusive lock, Read and WriteCopy under its shared lock (Read itself is
// a pread).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "engine/status.h"
#include "search/batch_reader.h"

namespace motiondb::search {

class FeatureFile {
 public:
  FeatureFile() = default;
  ~FeatureFile();
  FeatureFile(FeatureFile&& o) noexcept;
  FeatureFile& operator=(FeatureFile&& o) noexcept;
  FeatureFile(const FeatureFile&) = delete;
  FeatureFile& operator=(const FeatureFile&) = delete;

  // Opens a file written by Writer / SaveTo. kNotFound when absent; kInvalidArgument when its
  // header does not match (width, rows, token) or its size is not header + rows.
  static Result<FeatureFile> Open(const std::string& path, int width, std::uint64_t rows,
                                  std::uint64_t token);

  // Writes a new file row by row (Build's scan, or a rebuild of a missing file from the
  // database), then Finish opens it. Rows not written are zeros.
  class Writer {
   public:
    ~Writer();
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;
    static Result<std::unique_ptr<Writer>> Create(const std::string& path, int width,
                                                  std::uint64_t token);
    Status Write(std::uint64_t row, std::span<const double> features);
    // Fixes the row count in the header and opens the file for reading; the file keeps the
    // name it was created under (SaveTo renames it).
    Result<FeatureFile> Finish(std::uint64_t rows);

   private:
    Writer() = default;
    std::string path_;
    int fd_ = -1;
    int width_ = 0;
    std::uint64_t token_ = 0;
  };

  bool is_open() const { return fd_ >= 0; }
  std::uint64_t rows() const { return rows_; }
  // Row `row` into out (width values): the in-memory replacement if Set, else the file's row.
  // False for a row beyond the file and never Set, or when the read fails.
  bool Read(std::uint64_t row, std::span<double> out) const;
  // Read for many rows at once (an exact re-rank's): row i into out[i * width, (i + 1) * width),
  // the file's rows in one batch (batch_reader.h). Which rows were found, as Read says.
  std::vector<bool> ReadRows(std::span<const std::uint64_t> rows, std::span<double> out) const;
  // Replaces row `row` (may be past the file's end: a clip added since).
  void Set(std::uint64_t row, std::span<const double> features);
  // Makes `path` hold rows [0, rows) with every Set applied: renames the file this reads when
  // nothing was Set and it has another name, writes a new file otherwise (unchanged: nothing);
  // then reads from `path`.
  Status SaveTo(const std::string& path, std::uint64_t rows, std::uint64_t token);
  // SaveTo in two steps, so that readers go on during the long one: WriteCopy (const: Read may
  // run meanwhile, Set may not) writes `path`.tmp when SaveNeedsCopy; CommitCopy (exclusive)
  // renames it into place and reads from it, or only renames the file when nothing was copied.
  bool SaveNeedsCopy(std::uint64_t rows, std::uint64_t token) const;
  Status WriteCopy(const std::string& path, std::uint64_t rows, std::uint64_t token) const;
  Status CommitCopy(const std::string& path, std::uint64_t rows, std::uint64_t token, bool copied);

 private:
  void Close();
  std::string path_;
  int fd_ = -1;
  int width_ = 0;
  std::uint64_t rows_ = 0;   // rows in the file
  std::uint64_t token_ = 0;  // the index's token in the file's header
  bool temporary_ = false;   // written by Writer under a temporary name: removed unless saved
  std::unordered_map<std::uint64_t, std::vector<double>> changed_;
  std::unique_ptr<BatchReader> reader_ = std::make_unique<BatchReader>();  // null once moved from
};

}  // namespace motiondb::search
