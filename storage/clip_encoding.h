// What PutClip and PutSignature write, validated and encoded before any lock or connection
// is taken, the same way for every backend.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "engine/signature.h"
#include "engine/status.h"
#include "storage/repository.h"
#include "storage/source_codec.h"

namespace motiondb {

// Everything derived from a signature that is written with it (the signature row, its
// features and its major-group index row), encoded before any I/O or lock.
struct EncodedSignature {
  std::string settings;
  std::string data;
  std::string features;
  std::string major_key;
  std::string canonical_key;  // "" = NULL
  int major_count = 0;
  double ec = 0;
  double sigma = 0;
};
// s must have a major group (ValidateSignatureFor).
EncodedSignature EncodeForStorage(const Signature& s);

// A clip validated and encoded for insertion, before any lock or connection is taken: what
// both backends' PutClip and PutClips write.
struct PreparedClip {
  const NewClip* in = nullptr;  // the caller's, alive until its put returns
  std::string id;               // ContentId of the source
  std::string hierarchy;
  std::string skeleton_id;
  std::string canonical;
  std::string parent_ids;  // comma-separated
  EncodedSource source;    // compressed here (raw: store in->source)
  EncodedSignature sig;
  std::vector<EncodedSignature> extras;
};
// Validates and encodes `in`, compressing its source with `sources` (one encoder serves a
// whole batch). `encode_source(id)` says whether to compress the source: false for a clip the
// backend stores already (it is written as nothing), which spares a re-sent clip the
// compression; a stale answer is harmless either way.
Result<PreparedClip> PrepareClip(const NewClip& in, SourceEncoder& sources,
                                 const std::function<bool(const std::string&)>& encode_source);

}  // namespace motiondb
