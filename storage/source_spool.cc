#include "storage/source_spool.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace motiondb {
namespace {

constexpr std::string_view kSuffix = ".tmp";

Status IoError(const std::string& what, const std::string& path, int err) {
  const std::string message = what + " " + path + ": " + std::strerror(err);
  if (err == ENOSPC || err == EDQUOT) return ResourceExhausted(message + " (disk full)");
  return Unavailable(message);
}

}  // namespace

Result<std::unique_ptr<SourceSpool>> SourceSpool::Create(const std::string& dir, bool adoptable,
                                                         bool sync) {
  if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
    return IoError("cannot create folder", dir, errno);
  }
  std::string path = dir + "/spool-XXXXXX";
  path.append(kSuffix);
  UniqueFd fd(::mkostemps(path.data(), static_cast<int>(kSuffix.size()), O_CLOEXEC));
  if (!fd.ok()) return IoError("cannot create", path, errno);
  if (!adoptable) {
    ::unlink(path.c_str());  // nameless: nothing is left behind
    path.clear();
    sync = false;
  } else {
    ::fchmod(fd.get(), 0644);  // as a source file of the library; mkostemps makes it 0600
  }
  return std::unique_ptr<SourceSpool>(new SourceSpool(dir, std::move(path), std::move(fd), sync));
}

SourceSpool::~SourceSpool() {
  if (!path_.empty()) ::unlink(path_.c_str());
}

Status SourceSpool::Append(std::string_view bytes) {
  if (!fd_.ok()) return Internal("spool " + path_ + " is finished");
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_.get(), bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return IoError("cannot write", path_, errno);
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
    size_ += static_cast<std::size_t>(n);
  }
  return Status::Ok();
}

Status SourceSpool::Finish() {
  if (!fd_.ok()) return Internal("spool " + path_ + " is finished");
  if (sync_ && ::fdatasync(fd_.get()) != 0) return IoError("cannot sync", path_, errno);
  MOTIONDB_ASSIGN_OR_RETURN(mapped_, MappedFile::Map(fd_.get(), size_, path_));
  if (!fd_.Close()) return IoError("cannot close", path_, errno);
  synced_ = sync_;
  return Status::Ok();
}

}  // namespace motiondb
