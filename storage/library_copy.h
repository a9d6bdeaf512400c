// Copying a whole library from one Repository to another (SQLite -> PostgreSQL and back, or
// a backup to a fresh SQLite file), through the Repository interface only, so any two
// backends work.
//
// Per clip: name, tags, source bytes (hence the id), the parsed motion and hierarchy (bit for
// bit), every stored signature (the main one stays the main one), provenance, reader version
// and creation time. A clip whose bytes the destination already has is left as it is there
// (PutClip's content addressing), so a copy can be re-run after an interruption and adds only
// what is missing. Each clip is one PutClip transaction on the destination.
//
// With `verify`, every clip is read back from the destination and compared field by field
// with the source (signatures by their encoded bytes); the first difference is kInternal.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "storage/repository.h"

namespace motiondb {

struct CopyOptions {
  bool verify = true;
  int page_size = 200;
  // Called after each clip (may be empty), e.g. for a progress line.
  std::function<void(const ClipInfo&, bool created)> on_clip;
};

struct CopyReport {
  std::int64_t clips = 0;         // clips read from the source
  std::int64_t created = 0;       // of which the destination did not have yet
  std::int64_t signatures = 0;    // signatures copied (all settings)
  std::int64_t source_bytes = 0;  // total size of the clips' source bytes
  std::int64_t verified = 0;      // clips compared after the copy (0 without verify)
};

Result<CopyReport> CopyLibrary(Repository& from, Repository& to, const CopyOptions& options = {});

// Compares one clip in two repositories: metadata (name, tags, sizes, provenance, reader
// version, creation time), source bytes, motion and hierarchy, and every signature. Ok when
// equal; kInternal naming the first difference.
Status CompareClip(Repository& a, Repository& b, std::string_view id);

}  // namespace motiondb
