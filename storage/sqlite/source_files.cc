#include "storage/sqlite/source_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <utility>

#include "engine/file_io.h"
#include "storage/content_id.h"
#include "storage/unique_fd.h"

namespace motiondb {
namespace {

constexpr std::string_view kTempSuffix = ".tmp";

// fsync of a folder, so that a rename or a new entry in it survives a power loss.
Status SyncDir(const std::string& dir) {
  UniqueFd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!fd.ok()) return IoError("cannot open folder", dir, errno);
  if (::fsync(fd.get()) != 0) return IoError("cannot sync folder", dir, errno);
  return Status::Ok();
}

}  // namespace

std::string SourceFiles::FolderOf(std::string_view id) const {
  std::string folder = dir_;
  folder.append("/").append(id.substr(0, 2));
  return folder;
}

std::string SourceFiles::PathOf(std::string_view id) const {
  std::string path = FolderOf(id);
  path.append("/").append(id);
  return path;
}

Result<std::unique_ptr<SourceSpool>> SourceFiles::Spool() const {
  MOTIONDB_RETURN_IF_ERROR(MakeFolders());
  // A name of its own: spools of the same clip by two calls, or two processes, never meet.
  return SourceSpool::Create(dir_, /*adoptable=*/true, sync_);
}

Result<std::unique_ptr<SourceSpool>> SourceFiles::Stage(
    std::string_view bytes, const std::function<bool()>& abandon) const {
  static_assert(kStagePieceBytes % SourceSpool::kDirectAlign == 0, "whole pieces go direct");
  MOTIONDB_ASSIGN_OR_RETURN(std::unique_ptr<SourceSpool> spool, Spool());
  for (std::size_t at = 0; at < bytes.size(); at += kStagePieceBytes) {
    if (abandon && abandon()) return Cancelled("staging a source was abandoned");
    MOTIONDB_RETURN_IF_ERROR(spool->AppendUncached(bytes.substr(at, kStagePieceBytes)));
  }
  MOTIONDB_RETURN_IF_ERROR(spool->Finish());
  return spool;
}

Status SourceFiles::MakeFolder(const std::string& folder, const std::string& parent) const {
  if (::mkdir(folder.c_str(), 0755) == 0) {
    // A new folder's entry in its parent must reach the disk too.
    return sync_ ? SyncDir(parent) : Status::Ok();
  }
  return errno == EEXIST ? Status::Ok() : IoError("cannot create folder", folder, errno);
}

Status SourceFiles::MakeFolders(std::string_view id) const {
  const std::filesystem::path up = std::filesystem::path(dir_).parent_path();
  MOTIONDB_RETURN_IF_ERROR(MakeFolder(dir_, up.empty() ? std::string(".") : up.string()));
  return id.empty() ? Status::Ok() : MakeFolder(FolderOf(id), dir_);
}

Status SourceFiles::Adopt(SourceSpool& spool, std::string_view id) const {
  // A spool is made at the top of the folder, before its id is known.
  MOTIONDB_RETURN_IF_ERROR(MakeFolders(id));
  const std::string path = PathOf(id);
  if (::rename(spool.path().c_str(), path.c_str()) != 0) {
    return IoError("cannot rename", spool.path(), errno);  // the spool still removes its file
  }
  spool.Adopted();
  if (sync_) {
    if (Status s = SyncDir(FolderOf(id)); !s.ok()) {
      ::unlink(path.c_str());
      return s;
    }
  }
  return Status::Ok();
}

Status SourceFiles::Write(std::string_view id, std::string_view bytes) const {
  if (!IsWellFormedId(id)) return Internal("no source file for id " + std::string(id));
  MOTIONDB_ASSIGN_OR_RETURN(const std::unique_ptr<SourceSpool> spool, Stage(bytes));
  return Adopt(*spool, id);
}

Result<std::string> SourceFiles::Read(std::string_view id, std::int64_t expected_size,
                                      std::int64_t begin, std::int64_t n) const {
  const std::string path = PathOf(id);
  auto damaged = [&](const std::string& what) {
    return Internal("stored source of clip " + std::string(id) + ": " + what + " (" + path + ")");
  };
  if (!IsWellFormedId(id)) return damaged("not a clip id");
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd.ok()) return damaged(std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    return damaged(std::string("cannot stat: ") + std::strerror(errno));
  }
  if (st.st_size != expected_size) {
    return damaged("file holds " + std::to_string(st.st_size) + " bytes, the clip " +
                   std::to_string(expected_size));
  }
  std::string out(static_cast<std::size_t>(n), '\0');
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t r = ::pread(fd.get(), out.data() + done, out.size() - done,
                              static_cast<off_t>(begin + static_cast<std::int64_t>(done)));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return damaged(std::string("cannot read: ") + std::strerror(errno));
    if (r == 0) return damaged("file ended early");
    done += static_cast<std::size_t>(r);
  }
  return out;
}

void SourceFiles::Remove(std::string_view id) const {
  if (IsWellFormedId(id)) ::unlink(PathOf(id).c_str());
}

Result<std::int64_t> SourceFiles::RemoveOrphans(
    const std::function<Result<bool>(std::string_view id)>& referenced) const {
  namespace fs = std::filesystem;
  std::int64_t removed = 0;
  try {
    if (!fs::is_directory(dir_)) return removed;
    for (const fs::directory_entry& sub : fs::directory_iterator(dir_)) {
      if (!sub.is_directory()) {
        // An upload's spool (source_spool.h) a crash left.
        const std::string name = sub.path().filename().string();
        if (name.starts_with("spool-") && name.ends_with(kTempSuffix) && fs::remove(sub.path())) {
          ++removed;
        }
        continue;
      }
      for (const fs::directory_entry& file : fs::directory_iterator(sub.path())) {
        const std::string name = file.path().filename().string();
        bool keep = false;
        if (IsWellFormedId(name)) {
          MOTIONDB_ASSIGN_OR_RETURN(keep, referenced(name));
        } else if (!name.ends_with(kTempSuffix)) {
          continue;  // not ours: left alone
        }
        // A temporary file is a write a crash cut short.
        if (!keep && fs::remove(file.path())) ++removed;
      }
    }
  } catch (const fs::filesystem_error& e) {
    return Unavailable("cannot clean the source files in " + dir_ + ": " + e.what());
  }
  return removed;
}

}  // namespace motiondb
