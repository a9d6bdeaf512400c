// Which stored clips may be FindSimilar results (similar_search.h): the tag filter of
// ListClips and the choice to leave derived clips (stored blends) out.
#pragma once

#include <algorithm>

#include "storage/repository.h"

namespace motiondb::search {

// Every condition must hold.
struct SimilarFilter {
  Tags tags;                     // every key=value pair must be a tag of the clip (ListClips)
  bool include_derived = false;  // false: clips whose provenance names parents are left out

  // A derived clip: a stored blend (a provenance with at least one parent id).
  static bool IsDerived(const std::optional<Provenance>& provenance) {
    return provenance && !provenance->parent_ids.empty();
  }
  bool Matches(const Tags& clip_tags, bool derived) const {
    if (derived && !include_derived) return false;
    return std::all_of(tags.begin(), tags.end(), [&](const auto& kv) {
      auto it = clip_tags.find(kv.first);
      return it != clip_tags.end() && it->second == kv.second;
    });
  }
  bool Matches(const ClipInfo& info) const {
    return Matches(info.tags, IsDerived(info.provenance));
  }
};

}  // namespace motiondb::search
