#include "engine/file_io.h"

#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace motiondb {

Status IoError(const std::string& what, const std::string& path, int err) {
  const std::string message = what + " " + path + ": " + std::strerror(err);
  if (err == ENOSPC || err == EDQUOT) return ResourceExhausted(message + " (disk full)");
  return Unavailable(message);
}

Status WriteAll(int fd, const void* data, std::size_t n, const std::string& path,
                long long offset) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t wrote =
        offset < 0 ? ::write(fd, p, n) : ::pwrite(fd, p, n, static_cast<off_t>(offset));
    if (wrote < 0) {
      if (errno == EINTR) continue;
      return IoError("cannot write", path, errno);
    }
    p += wrote;
    n -= static_cast<std::size_t>(wrote);
    if (offset >= 0) offset += wrote;
  }
  return Status::Ok();
}

Result<NewFile> CreateFile(const std::string& dir, const std::string& prefix,
                           const std::string& suffix, bool nameless) {
  NewFile f;
  f.path = dir + "/" + prefix + "XXXXXX" + suffix;
  f.fd = ::mkostemps(f.path.data(), static_cast<int>(suffix.size()), O_CLOEXEC);
  if (f.fd < 0) return IoError("cannot create", f.path, errno);
  if (nameless) {
    ::unlink(f.path.c_str());
    f.path.clear();
  }
  return f;
}

}  // namespace motiondb
