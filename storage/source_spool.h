// A clip's source written to a file as its upload's chunks arrive, so that the daemon never
// holds a large source whole in memory; then mapped read-only for the parse
// (engine/mapped_file.h), which gives its pages back as it reads them.
//
// On a SQLite library with source files the spool is a temporary file in `<db>.sources/`,
// which the put renames into place (it is then the clip's StagedSource: nothing is written
// twice); a spool that is not adopted removes its file when destroyed, and one a crash leaves
// behind is a `.tmp` file, which SourceFiles::RemoveOrphans takes at the next open. Elsewhere
// it is a nameless file in the daemon's spool folder (unlinked as soon as it is made), which
// goes with the upload whatever happens to the process.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>

#include "engine/mapped_file.h"
#include "storage/repository.h"
#include "storage/unique_fd.h"

namespace motiondb {

class SourceSpool final : public StagedSource {
 public:
  // A new empty spool file in `dir` (created if missing). `adoptable`: it keeps a name, for a put
  // to rename into place, and `sync` makes Finish make the bytes durable (fdatasync), as a
  // source about to be adopted into a library must be; else it has no name. kResourceExhausted
  // on a full disk, kUnavailable on any other I/O error.
  static Result<std::unique_ptr<SourceSpool>> Create(const std::string& dir, bool adoptable,
                                                     bool sync);
  ~SourceSpool() override;
  SourceSpool(const SourceSpool&) = delete;
  SourceSpool& operator=(const SourceSpool&) = delete;

  // Appends `bytes` to the file (before Finish). Errors as Create's.
  Status Append(std::string_view bytes);
  // As Append, but past the page cache (O_DIRECT, through an aligned buffer) where the file
  // system allows it, for a source written whole that nothing reads back soon (a staged one):
  // a buffered write copies every byte into newly allocated cache pages, which cost the daemon
  // about as much CPU as parsing the source. Every piece but the last must be a multiple of
  // kDirectAlign bytes; after one that is not, appends are buffered.
  Status AppendUncached(std::string_view bytes);
  static constexpr std::size_t kDirectAlign = 4096;  // 512-byte and 4 KiB logical blocks
  static constexpr std::size_t kDirectBufferBytes = std::size_t{1} << 20;
  std::size_t size() const { return size_; }
  // Syncs if asked and maps the file: bytes() are then its contents.
  Status Finish();
  std::string_view bytes() const { return mapped_.bytes(); }
  // Finished, and its bytes made durable.
  bool synced() const { return synced_; }
  const MappedFile& mapped() const { return mapped_; }

  // The file, for a put that renames it into place ("" for one without a name); after Adopted()
  // it is no longer removed.
  const std::string& path() const { return path_; }
  void Adopted() { path_.clear(); }
  // The folder it is in (for other scratch files of the same upload: engine/motion_rows.h).
  const std::string& dir() const { return dir_; }

 private:
  SourceSpool(std::string dir, std::string path, UniqueFd fd, bool sync)
      : dir_(std::move(dir)), path_(std::move(path)), fd_(std::move(fd)), sync_(sync) {}

  // The file, or for one without a name the folder it is in (for messages).
  std::string Name() const { return path_.empty() ? "a spool in " + dir_ : path_; }
  // Writes `n` bytes at offset size_ (the file's end); `n` and the buffer aligned when direct.
  Status WriteAtEnd(const char* data, std::size_t n);
  // The file cut back to size_ (after a direct write's padding).
  Status Truncate();
  // Turns O_DIRECT on or off; false if the file system refuses it.
  bool SetDirect(bool on);

  std::string dir_;
  std::string path_;
  UniqueFd fd_;
  bool sync_ = false;
  std::size_t size_ = 0;
  bool synced_ = false;
  bool direct_refused_ = false;  // the file system has no O_DIRECT: every append buffered
  std::unique_ptr<char, void (*)(void*)> direct_buffer_{nullptr, &std::free};
  MappedFile mapped_;
};

}  // namespace motiondb
