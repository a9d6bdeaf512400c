#include "storage/source_spool.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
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
  MOTIONDB_RETURN_IF_ERROR(WriteAtEnd(bytes.data(), bytes.size()));
  size_ += bytes.size();
  return Status::Ok();
}

Status SourceSpool::AppendUncached(std::string_view bytes) {
  if (!fd_.ok()) return Internal("spool " + Name() + " is finished");
  if (size_ % kDirectAlign != 0 || !SetDirect(true)) return Append(bytes);
  if (direct_buffer_ == nullptr) {
    direct_buffer_.reset(static_cast<char*>(std::aligned_alloc(kDirectAlign, kDirectBufferBytes)));
    if (direct_buffer_ == nullptr) {
      SetDirect(false);
      return Append(bytes);
    }
  }
  char* const buffer = direct_buffer_.get();
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t n = std::min(kDirectBufferBytes, bytes.size() - at);
    const std::size_t padded = (n + kDirectAlign - 1) / kDirectAlign * kDirectAlign;
    std::memcpy(buffer, bytes.data() + at, n);
    std::memset(buffer + n, 0, padded - n);
    if (!WriteAtEnd(buffer, padded).ok()) {
      // A file system that takes the flag but not the write (or a full disk, which the
      // buffered write reports): the rest buffered, from this block on, and any padding that
      // reached the file cut off.
      SetDirect(false);
      direct_refused_ = true;
      MOTIONDB_RETURN_IF_ERROR(Append(bytes.substr(at)));
      return Truncate();
    }
    size_ += n;
    at += n;
    if (padded != n) {  // the last piece: its padding cut off, and appends buffered from here
      SetDirect(false);
      return Truncate();
    }
  }
  SetDirect(false);
  return Status::Ok();
}

Status SourceSpool::WriteAtEnd(const char* data, std::size_t n) {
  return WriteAll(fd_.get(), data, n, Name(), static_cast<long long>(size_));
}

Status SourceSpool::Truncate() {
  if (::ftruncate(fd_.get(), static_cast<off_t>(size_)) != 0) {
    return IoError("cannot truncate", Name(), errno);
  }
  return Status::Ok();
}

bool SourceSpool::SetDirect(bool on) {
  if (on && direct_refused_) return false;
  const int flags = ::fcntl(fd_.get(), F_GETFL);
  if (flags >= 0 &&
      ::fcntl(fd_.get(), F_SETFL, on ? (flags | O_DIRECT) : (flags & ~O_DIRECT)) == 0) {
    return true;
  }
  if (on) direct_refused_ = true;
  return false;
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
