#include "client/rpc_batch_upload.h"

#include <algorithm>
#include <thread>

namespace motiondb::cli {

grpc::Status UploadClipsCall(v1::MotionDb::Stub& stub,
                             const std::function<bool(BatchClip* clip)>& next,
                             const std::function<void(const v1::UploadClipsResponse&)>& on_answer) {
  auto ctx = MakeContext();
  auto stream = stub.UploadClips(ctx.get());
  // The server answers each group while later clips are still being sent: read concurrently,
  // or both sides could wait on full flow-control windows.
  std::thread reader([&] {
    v1::UploadClipsResponse answer;
    while (stream->Read(&answer)) on_answer(answer);
  });
  bool open = true;
  BatchClip clip;
  v1::UploadClipsRequest msg;
  while (open && next(&clip)) {
    const std::string_view bytes = clip.bytes.empty() ? clip.view : clip.bytes;
    const std::size_t size = bytes.size();
    *msg.mutable_header() = std::move(clip.header);
    msg.mutable_header()->set_size_bytes(static_cast<std::int64_t>(size));
    open = stream->Write(msg);
    for (std::size_t off = 0; open && off < size; off += kChunkBytes) {
      if (off == 0 && size <= kChunkBytes && !clip.bytes.empty()) {
        msg.set_chunk(std::move(clip.bytes));  // a small clip of its own: one chunk, no copy
      } else {
        // One buffer for every chunk.
        msg.mutable_chunk()->assign(bytes.data() + off, std::min(kChunkBytes, size - off));
      }
      open = stream->Write(msg);
    }
    clip = BatchClip{};
  }
  // A failed write means the call has ended (its status comes from Finish).
  stream->WritesDone();
  reader.join();
  return stream->Finish();
}

}  // namespace motiondb::cli
