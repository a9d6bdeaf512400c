// Large clip sources kept as files beside a SQLite library, in `<db>.sources/`, one file per
// clip named by its id (`<db>.sources/ab/ab12...`, a folder per first two hex digits).
//
// Why: a source in a row goes through SQLite's WAL and is copied into the database file again
// at the checkpoint, page by page. For a source of kSourceFileMinBytes or more that was a
// quarter of the daemon's CPU on large clips; as a file it is written once.
//
// Consistency with the database (sqlite_repository.cc): a file is put in place (renamed from
// a spool, storage/source_spool.h, written and synced as the upload arrived or while the clip
// was analyzed, or written by the put) under the
// writer's lock and inside the transaction that inserts its row, only when that row does not
// exist yet, and it is complete on disk (fdatasync unless synchronous = off) before the COMMIT;
// a clip that is then not stored has its file removed. A delete removes the file after its
// COMMIT. A crash in between leaves a file without a row, or a temporary file, which
// RemoveOrphans takes away when the library is next opened for writing. Files never change
// once written: a clip's bytes are its id.
//
// Thread-safe: every method is a few system calls on paths of its own.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>

#include "engine/status.h"
#include "storage/source_spool.h"

namespace motiondb {

// Sources from this size on are kept as files (the smaller are compressed into their rows).
inline constexpr std::size_t kSourceFileMinBytes = std::size_t{1} << 20;

class SourceFiles {
 public:
  // `dir` is created (with its parent's permissions) on the first Write; `sync` asks for
  // fdatasync of every file and folder written (off for synchronous = off).
  SourceFiles(std::string dir, bool sync) : dir_(std::move(dir)), sync_(sync) {}

  // The folder for the library at `db_path`.
  static std::string DirFor(const std::string& db_path) { return db_path + ".sources"; }
  const std::string& dir() const { return dir_; }
  bool sync() const { return sync_; }

  // Writes `bytes` as clip `id`'s source, replacing a file left by a crash. kResourceExhausted
  // on a full disk, kUnavailable on any other I/O error; nothing is left behind on failure.
  Status Write(std::string_view id, std::string_view bytes) const;
  // Write in steps: Spool makes an empty spool in the folder (a temporary file, synced when
  // finished if this syncs), which an upload fills as it arrives; Stage fills one from `bytes`
  // and finishes it, anytime (`abandon`, asked between kStagePieceBytes pieces, stops it:
  // kCancelled, nothing left); Adopt renames a finished spool into place as clip `id`'s source
  // (under the writer's lock, as Write). A spool not adopted removes its file.
  Result<std::unique_ptr<SourceSpool>> Spool() const;
  Result<std::unique_ptr<SourceSpool>> Stage(std::string_view bytes,
                                             const std::function<bool()>& abandon = {}) const;
  static constexpr std::size_t kStagePieceBytes = std::size_t{8} << 20;
  Status Adopt(SourceSpool& spool, std::string_view id) const;
  // The `n` bytes from `begin` (within `expected_size`) of clip `id`'s file. `expected_size` is
  // the clip's byte_size: a missing file, or one of another size, is kInternal naming the clip
  // and the file (a reader racing the clip's delete sees that too).
  Result<std::string> Read(std::string_view id, std::int64_t expected_size, std::int64_t begin,
                           std::int64_t n) const;
  // Removes clip `id`'s file if there is one (best effort: a file left is an orphan, which
  // RemoveOrphans takes at the next open).
  void Remove(std::string_view id) const;
  // Removes every file not `referenced` (and temporary files of writes a crash cut short);
  // returns how many went. Called with no write transaction able to run beside it.
  Result<std::int64_t> RemoveOrphans(
      const std::function<Result<bool>(std::string_view id)>& referenced) const;

  std::string PathOf(std::string_view id) const;

 private:
  // Creates the folder (and clip `id`'s folder in it, unless id is empty) if missing, synced
  // into their parents.
  Status MakeFolders(std::string_view id = {}) const;
  Status MakeFolder(const std::string& folder, const std::string& parent) const;
  std::string FolderOf(std::string_view id) const;

  std::string dir_;
  bool sync_ = true;
};

}  // namespace motiondb
