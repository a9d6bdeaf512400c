// The few POSIX file steps the scratch and spool files share (engine/motion_rows.h,
// engine/frame_track.h, storage/source_spool.h, storage/sqlite/source_files.h), each turning
// errno into a Status once, the same way.
#pragma once

#include <cstddef>
#include <string>

#include "engine/status.h"

namespace motiondb {

// "WHAT PATH: <strerror>" for errno `err`: kResourceExhausted, with " (disk full)", for a full
// disk or quota, kUnavailable for any other error.
Status IoError(const std::string& what, const std::string& path, int err);
// Writes all `n` bytes at the file's position, or at `offset` if it is given (pwrite), again
// after a short write or EINTR; an error says "cannot write PATH".
Status WriteAll(int fd, const void* data, std::size_t n, const std::string& path,
                long long offset = -1);
// A new file in `dir` named from `prefix` + a unique suffix + `suffix` (mkostemps), returned as
// an open descriptor and its path; with `nameless`, unlinked at once (the file goes with its
// last descriptor, whatever happens to the process) and the path is "".
struct NewFile {
  int fd = -1;
  std::string path;
};
Result<NewFile> CreateFile(const std::string& dir, const std::string& prefix,
                           const std::string& suffix, bool nameless);

}  // namespace motiondb
