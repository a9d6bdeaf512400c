// Reading a file the user named on the command line: the whole file, or the operating system's
// reason it cannot be read ("walk.bvh: No such file or directory").
#pragma once

#include <string>

namespace motiondb::cli {

// Reads `path` whole into *bytes. On failure returns false and sets *error to
// "PATH: <strerror>" (a folder: "PATH: Is a directory").
bool ReadInputFile(const std::string& path, std::string* bytes, std::string* error);

// Whether `path` can be opened for reading; on false *error is as ReadInputFile's.
bool CanReadInputFile(const std::string& path, std::string* error);

}  // namespace motiondb::cli
