#include "storage/spare_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

namespace motiondb {

bool SpareFile::Ensure() {
  if (path_.empty()) return false;
  if (in_place_) return true;
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) return false;
  // posix_fallocate allocates real blocks (tmpfs and ext4 alike); a sparse file would free
  // nothing when removed.
  const int err = ::posix_fallocate(fd, 0, bytes_);
  const bool synced = err == 0 && ::fsync(fd) == 0;
  ::close(fd);
  if (!synced) {
    ::unlink(path_.c_str());  // a partial spare holds blocks the database needs now
    return false;
  }
  in_place_ = true;
  return true;
}

bool SpareFile::Release() {
  if (path_.empty()) return false;
  const bool was = ::unlink(path_.c_str()) == 0;
  in_place_ = false;
  return was;
}

}  // namespace motiondb
