#include "storage/source_spool.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <utility>

#include "engine/file_io.h"

namespace motiondb {

Result<std::unique_ptr<SourceSpool>> SourceSpool::Create(const std::string& dir, bool adoptable,
                                                         bool sync) {
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    return IoError("cannot create folder", dir, errno);
  }
  // Nameless unless a put is to rename it: nothing is left behind.
  MOTIONDB_ASSIGN_OR_RETURN(NewFile file, CreateFile(dir, "spool-", ".tmp", !adoptable));
  UniqueFd fd(file.fd);
  if (adoptable) ::fchmod(fd.get(), 0644);  // as a source file of the library, not 0600
  return std::unique_ptr<SourceSpool>(
      new SourceSpool(dir, std::move(file.path), std::move(fd), adoptable && sync));
}

SourceSpool::~SourceSpool() {
  if (!path_.empty()) ::unlink(path_.c_str());
}

Status SourceSpool::Append(std::string_view bytes) {
  if (!fd_.ok()) return Internal("spool " + Name() + " is finished");
  MOTIONDB_RETURN_IF_ERROR(WriteAll(fd_.get(), bytes.data(), bytes.size(), Name()));
  size_ += bytes.size();
  return Status::Ok();
}

Status SourceSpool::Finish() {
  if (!fd_.ok()) return Internal("spool " + Name() + " is finished");
  if (sync_ && ::fdatasync(fd_.get()) != 0) return IoError("cannot sync", Name(), errno);
  MOTIONDB_ASSIGN_OR_RETURN(mapped_, MappedFile::Map(fd_.get(), size_, Name()));
  if (!fd_.Close()) return IoError("cannot close", Name(), errno);
  synced_ = sync_;
  return Status::Ok();
}

}  // namespace motiondb
