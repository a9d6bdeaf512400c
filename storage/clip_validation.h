// Backend-independent checks and encodings of what PutClip/ListClips accept (the limits and
// rules of storage/repository.h), so every Repository backend refuses the same inputs with the
// same messages, and encode what they write the same way. Used by both the SQLite and the
// PostgreSQL backend.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/signature.h"
#include "engine/status.h"
#include "storage/page_token.h"
#include "storage/repository.h"
#include "storage/source_codec.h"

namespace motiondb {

Status ValidateClipName(std::string_view name);  // 1..kMaxClipNameBytes, no NUL
Status ValidateTagKey(std::string_view key);     // [A-Za-z0-9_.-]{1,64}
Status ValidateTags(const Tags& tags);
Status ValidateClipId(std::string_view id);  // 64 lowercase hex digits
// A signature must describe the clip it is stored with (joints, frames) and have a major group.
Status ValidateSignatureFor(const Signature& s, int joints, int frames);

// The canonical-name list of a skeleton as stored: u32 count + (u32 length + bytes) each.
std::string EncodeNameList(const std::vector<std::string>& names);
Result<std::vector<std::string>> DecodeNameList(std::string_view blob);

// The smallest string greater than every string with this prefix, byte-wise; "" if none.
std::string PrefixUpperBound(std::string prefix);

// A ListClips request checked (page size, tag keys, page token) and turned into the one query
// both backends run: `columns` of clips c matching the filter, after the token's position, in
// (name, id) order, one row more than the page so the caller knows whether another follows.
// `placeholder(n)` spells the n-th bound parameter in the backend's dialect (?n, $n).
struct ListClipsQuery {
  struct Param {
    std::string value;
    bool bytes = false;  // a clip name or tag value (bytea in PostgreSQL), else text
  };
  int page_size = 0;
  std::string sql;
  std::vector<Param> params;  // in placeholder order; LIMIT page_size + 1 is the next one
};
Result<ListClipsQuery> PlanListClips(const ListClipsRequest& request, const PageTokenCodec& tokens,
                                     std::string_view columns,
                                     const std::function<std::string(int)>& placeholder);

// A query of the paper criterion (METHOD.md section 4), checked: the major group's cluster
// energy and spread, the key its major set is stored under for this kind of match ("" when
// nothing can match, e.g. a canonical match with an unmapped major joint, or a limit of 0), and
// how many answers are wanted.
struct PaperQuery {
  double ec = 0;
  double sigma = 0;
  std::string key;
  std::optional<int> limit;  // nullopt: every match
  // The |EC difference| to a stored major group of EC `other_ec` and spread `other_sigma` when
  // it is within both spreads, else nullopt. Tested here in C++ so that every backend (and the
  // bounded and unbounded queries) agree to the bit.
  std::optional<double> Delta(double other_ec, double other_sigma) const;
  // Appends the stored row (clip id, name, EC, spread) to `out` when it passes Delta; returns
  // whether it did.
  bool Keep(std::string clip_id, std::string name, double other_ec, double other_sigma,
            std::vector<PaperCandidate>& out) const;
  // Puts `candidates` in the order every FindPaperSimilar answers in (nearest in EC first, ties
  // by clip id) and keeps the first `limit`.
  void Finish(std::vector<PaperCandidate>& candidates) const;
};
// kInvalidArgument for a query without a finite major group or a negative limit.
Result<PaperQuery> PlanPaperQuery(const Signature& query, MajorMatch match,
                                  std::optional<int> limit = std::nullopt);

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
  std::string motion_blob;
  EncodedSource source;  // compressed here (raw: store in->source)
  EncodedSignature sig;
  std::vector<EncodedSignature> extras;
};
// Validates and encodes `in`. `encode_source(id)` says whether to compress the source: false
// for a clip the backend stores already (it is written as nothing), which spares a re-sent clip
// the compression; a stale answer is harmless either way.
Result<PreparedClip> PrepareClip(const NewClip& in,
                                 const std::function<bool(const std::string&)>& encode_source);

// A clip id prefix for Repository::FindClipsByIdPrefix: 1..64 lowercase hex digits.
Status ValidateClipIdPrefix(std::string_view prefix);
// A row limit of the handle lookups: >= 1.
Status ValidateLookupLimit(int limit);

}  // namespace motiondb
