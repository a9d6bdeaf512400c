#include "engine/motion_rows.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "engine/file_io.h"

namespace motiondb {

Result<std::unique_ptr<MotionSpill>> MotionSpill::Create(const std::string& dir) {
  // Nameless: nothing is left behind, whatever happens to the process.
  MOTIONDB_ASSIGN_OR_RETURN(const NewFile file, CreateFile(dir, "motion-", "", /*nameless=*/true));
  return std::unique_ptr<MotionSpill>(new MotionSpill(file.fd, dir));
}

MotionSpill::~MotionSpill() {
  if (fd_ >= 0) ::close(fd_);
}

Status MotionSpill::Append(std::span<const double> values) {
  MOTIONDB_RETURN_IF_ERROR(
      WriteAll(fd_, values.data(), values.size_bytes(), "the motion spill in " + dir_));
  written_ += values.size();
  return Status::Ok();
}

Status MotionSpill::Reset() {
  if (::ftruncate(fd_, 0) != 0 || ::lseek(fd_, 0, SEEK_SET) != 0) {
    return IoError("cannot empty the motion spill in", dir_, errno);
  }
  written_ = 0;
  return Status::Ok();
}

Status MotionSpill::Finish(int frames, int channels, double frame_time) {
  if (static_cast<std::size_t>(frames) * static_cast<std::size_t>(channels) != written_) {
    return Internal("the motion spill holds " + std::to_string(written_) + " values, not " +
                    std::to_string(frames) + " x " + std::to_string(channels));
  }
  SetShape(frames, channels, frame_time);
  return Status::Ok();
}

const double* MotionSpill::Read(int first, int count, std::vector<double>& scratch) const {
  const std::size_t n = static_cast<std::size_t>(std::max(count, 0)) * channels();
  if (scratch.size() < n) scratch.resize(n);
  char* p = reinterpret_cast<char*>(scratch.data());
  std::size_t left = n * sizeof(double);
  auto at = static_cast<off_t>(static_cast<std::size_t>(first) * channels() * sizeof(double));
  while (left > 0) {
    const ssize_t got = ::pread(fd_, p, left, at);
    if (got <= 0) {
      if (got < 0 && errno == EINTR) continue;
      const int err = got < 0 ? errno : EIO;
      std::fill(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(n), 0.0);
      std::lock_guard lock(error_mu_);
      if (!failed_.load()) {
        error_ = "cannot read the motion spill in " + dir_ + ": " + std::strerror(err);
        failed_.store(true);
      }
      break;
    }
    p += got;
    at += got;
    left -= static_cast<std::size_t>(got);
  }
  return scratch.data();
}

Status MotionSpill::status() const {
  if (!failed_.load()) return Status::Ok();
  std::lock_guard lock(error_mu_);
  return Unavailable(error_);
}

}  // namespace motiondb
