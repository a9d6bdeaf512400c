#include "search/feature_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

namespace motiondb::search {

namespace {

constexpr std::uint32_t kMagic = 0x53544546;  // "FETS"
constexpr std::uint32_t kFormat = 1;

struct Header {
  std::uint32_t magic = kMagic;
  std::uint32_t format = kFormat;
  std::uint32_t width = 0;
  std::uint32_t reserved = 0;
  std::uint64_t rows = 0;
  std::uint64_t token = 0;
};
static_assert(sizeof(Header) == 32);

Status Errno(const std::string& what, const std::string& path) {
  return Unavailable(what + " " + path + ": " + std::strerror(errno));
}

bool PwriteAll(int fd, const void* buf, std::size_t n, off_t at) {
  const auto* p = static_cast<const char*>(buf);
  while (n > 0) {
    const ssize_t r = ::pwrite(fd, p, n, at);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
    at += r;
  }
  return true;
}

}  // namespace

FeatureFile::~FeatureFile() { Close(); }

FeatureFile::FeatureFile(FeatureFile&& o) noexcept { *this = std::move(o); }

FeatureFile& FeatureFile::operator=(FeatureFile&& o) noexcept {
  if (this != &o) {
    Close();
    path_ = std::move(o.path_);
    fd_ = std::exchange(o.fd_, -1);
    width_ = o.width_;
    rows_ = o.rows_;
    token_ = o.token_;
    temporary_ = std::exchange(o.temporary_, false);
    changed_ = std::move(o.changed_);
    reader_ = std::move(o.reader_);
  }
  return *this;
}

void FeatureFile::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  // A file Build wrote and nobody saved: not left beside the database.
  if (temporary_) ::unlink(path_.c_str());
  temporary_ = false;
}

Result<FeatureFile> FeatureFile::Open(const std::string& path, int width, std::uint64_t rows,
                                      std::uint64_t token) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return NotFound("no file " + path);
    return Errno("opening", path);
  }
  FeatureFile f;
  f.fd_ = fd;
  f.path_ = path;
  f.width_ = width;
  Header h;
  struct stat st {};
  if (!PreadAll(fd, &h, sizeof h, 0) || ::fstat(fd, &st) != 0 || h.magic != kMagic ||
      h.format != kFormat || h.width != static_cast<std::uint32_t>(width) || h.rows != rows ||
      h.token != token ||
      static_cast<std::uint64_t>(st.st_size) != sizeof h + rows * width * sizeof(double)) {
    return InvalidArgument(path + ": not the feature rows of this index");
  }
  f.rows_ = rows;
  f.token_ = token;
  return f;
}

FeatureFile::Writer::~Writer() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(path_.c_str());  // never finished
  }
}

Result<std::unique_ptr<FeatureFile::Writer>> FeatureFile::Writer::Create(const std::string& path,
                                                                         int width,
                                                                         std::uint64_t token) {
  std::unique_ptr<Writer> w(new Writer());
  w->fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (w->fd_ < 0) return Errno("creating", path);
  w->path_ = path;
  w->width_ = width;
  w->token_ = token;
  return w;
}

Status FeatureFile::Writer::Write(std::uint64_t row, std::span<const double> features) {
  if (features.size() != static_cast<std::size_t>(width_)) {
    return InvalidArgument("feature row of the wrong width");
  }
  const off_t at = static_cast<off_t>(sizeof(Header) + row * width_ * sizeof(double));
  if (!PwriteAll(fd_, features.data(), features.size_bytes(), at)) return Errno("writing", path_);
  return Status::Ok();
}

Result<FeatureFile> FeatureFile::Writer::Finish(std::uint64_t rows) {
  Header h;
  h.width = static_cast<std::uint32_t>(width_);
  h.rows = rows;
  h.token = token_;
  const off_t size = static_cast<off_t>(sizeof h + rows * width_ * sizeof(double));
  if (!PwriteAll(fd_, &h, sizeof h, 0) || ::ftruncate(fd_, size) != 0) {
    return Errno("writing", path_);
  }
  ::close(fd_);
  fd_ = -1;
  Result<FeatureFile> f = Open(path_, width_, rows, token_);
  if (!f.ok()) {
    ::unlink(path_.c_str());
    return f.status();
  }
  f->temporary_ = true;
  return f;
}

bool FeatureFile::Read(std::uint64_t row, std::span<double> out) const {
  return ReadRows(std::span<const std::uint64_t>(&row, 1), out)[0];
}

std::vector<bool> FeatureFile::ReadRows(std::span<const std::uint64_t> rows,
                                        std::span<double> out) const {
  std::vector<bool> found(rows.size(), false);
  if (out.size() != rows.size() * static_cast<std::size_t>(width_)) return found;
  const std::size_t row_bytes = static_cast<std::size_t>(width_) * sizeof(double);
  std::vector<ReadPiece> pieces;
  std::vector<std::size_t> piece_of;  // index into rows
  for (std::size_t i = 0; i < rows.size(); ++i) {
    double* dest = out.data() + i * static_cast<std::size_t>(width_);
    if (!changed_.empty()) {
      auto it = changed_.find(rows[i]);
      if (it != changed_.end()) {
        std::memcpy(dest, it->second.data(), row_bytes);
        found[i] = true;
        continue;
      }
    }
    if (fd_ < 0 || rows[i] >= rows_) continue;
    pieces.push_back({static_cast<off_t>(sizeof(Header) + rows[i] * row_bytes), row_bytes, dest});
    piece_of.push_back(i);
  }
  if (reader_ && reader_->Read(fd_, pieces)) {
    for (std::size_t i : piece_of) found[i] = true;
  } else {
    for (std::size_t k = 0; k < pieces.size(); ++k) {  // one by one: which rows failed
      found[piece_of[k]] = PreadAll(fd_, pieces[k].out, row_bytes, pieces[k].offset);
    }
  }
  return found;
}

void FeatureFile::Set(std::uint64_t row, std::span<const double> features) {
  changed_[row].assign(features.begin(), features.end());
}

bool FeatureFile::SaveNeedsCopy(std::uint64_t rows, std::uint64_t token) const {
  return !(fd_ >= 0 && changed_.empty() && rows == rows_ && token == token_);
}

Status FeatureFile::WriteCopy(const std::string& path, std::uint64_t rows,
                              std::uint64_t token) const {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Errno("creating", tmp);
  Header h;
  h.width = static_cast<std::uint32_t>(width_);
  h.rows = rows;
  h.token = token;
  bool ok = PwriteAll(fd, &h, sizeof h, 0);
  // Copied in blocks of rows; each row from the changes, the old file, or zeros.
  constexpr std::uint64_t kBlock = 2048;
  const std::size_t row_bytes = width_ * sizeof(double);
  std::vector<double> buf(kBlock * width_);
  for (std::uint64_t first = 0; ok && first < rows; first += kBlock) {
    const std::uint64_t n = std::min(kBlock, rows - first);
    std::fill(buf.begin(), buf.end(), 0.0);
    const std::uint64_t from_file = first < rows_ ? std::min(n, rows_ - first) : 0;
    if (from_file > 0 && fd_ >= 0) {
      ok = PreadAll(fd_, buf.data(), from_file * row_bytes,
                    static_cast<off_t>(sizeof h + first * row_bytes));
    }
    for (std::uint64_t i = 0; ok && i < n && !changed_.empty(); ++i) {
      auto it = changed_.find(first + i);
      if (it != changed_.end()) std::memcpy(buf.data() + i * width_, it->second.data(), row_bytes);
    }
    if (ok)
      ok = PwriteAll(fd, buf.data(), n * row_bytes,
                     static_cast<off_t>(sizeof h + first * row_bytes));
  }
  if (::close(fd) != 0) ok = false;
  if (!ok) {
    const Status s = Errno("writing", tmp);
    ::unlink(tmp.c_str());
    return s;
  }
  return Status::Ok();
}

Status FeatureFile::CommitCopy(const std::string& path, std::uint64_t rows, std::uint64_t token,
                               bool copied) {
  if (!copied) {
    if (path == path_) return Status::Ok();
    if (::rename(path_.c_str(), path.c_str()) != 0) return Errno("renaming", path_);
    path_ = path;
    temporary_ = false;
    return Status::Ok();
  }
  const std::string tmp = path + ".tmp";
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const Status s = Errno("renaming", tmp);
    ::unlink(tmp.c_str());
    return s;
  }
  const bool was_temporary = temporary_ && path_ != path;
  const std::string old_path = path_;
  temporary_ = false;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (was_temporary) ::unlink(old_path.c_str());
  Result<FeatureFile> reopened = Open(path, width_, rows, token);
  if (!reopened.ok()) return reopened.status();
  *this = std::move(*reopened);
  return Status::Ok();
}

Status FeatureFile::SaveTo(const std::string& path, std::uint64_t rows, std::uint64_t token) {
  const bool copy = SaveNeedsCopy(rows, token);
  if (copy) MOTIONDB_RETURN_IF_ERROR(WriteCopy(path, rows, token));
  return CommitCopy(path, rows, token, copy);
}

}  // namespace motiondb::search
