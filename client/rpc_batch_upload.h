// One UploadClips call (proto: many clips in one stream, one answer per clip in order), for
// `motiondb upload` and `motiondb-bench upload`.
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "client/rpc_client.h"

namespace motiondb::cli {

// One clip to send: its header and its BVH bytes, held in `bytes` or, when that is empty, in
// `view`, which next() keeps valid until it is called again.
struct BatchClip {
  v1::UploadHeader header;
  std::string bytes;
  std::string_view view;
};

// Sends the clips next() produces (it fills *clip and returns true, or returns false at the
// end; called on this thread, one clip at a time, so only one clip's bytes are held here) as
// one UploadClips call, each in kChunkBytes chunks, and calls on_answer (on a second thread,
// in request order) with each clip's answer as it arrives. Returns the call's status: OK when
// the server answered every clip (each answer may still carry its own error); else the
// clips without an answer were not stored (or their answers were lost with the connection).
grpc::Status UploadClipsCall(v1::MotionDb::Stub& stub,
                             const std::function<bool(BatchClip* clip)>& next,
                             const std::function<void(const v1::UploadClipsResponse&)>& on_answer);

}  // namespace motiondb::cli
