// UploadClips: many clips in one call (proto: UploadClipsRequest). Clips are read into groups
// (max_batch_clips / max_batch_bytes), each group parsed and analyzed in parallel on the
// service's WorkPool, stored by one Repository::PutClips (one transaction), and answered clip
// by clip in request order after its commit.
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "server/clip_handle.h"
#include "server/service_support.h"
#include "storage/content_id.h"

namespace motiondb::server {
namespace {

// One clip of the group being read: its header and, until it is stored, its own error.
struct Slot {
  v1::UploadHeader header;
  grpc::Status error;     // OK while the clip is still good
  std::string spill_dir;  // a spooled clip's: where its parse writes its rows
};

void SetError(const grpc::Status& s, v1::UploadClipsResponse* out) {
  out->mutable_error()->set_code(static_cast<int>(s.error_code()));
  out->mutable_error()->set_message(s.error_message());
}

}  // namespace

grpc::Status MotionDbService::UploadClips(
    Ctx* ctx, grpc::ServerReaderWriter<v1::UploadClipsResponse, v1::UploadClipsRequest>* stream) {
  return Call("UploadClips", ctx, [&]() -> grpc::Status {
    StreamWatchdog::Watch watch(watchdog_, ctx);  // an idle stream is closed (stream_watchdog.h)
    v1::UploadClipsRequest msg;
    if (!stream->Read(&msg)) {
      if (CallCut(ctx)) return StreamCut(ctx, watch, watchdog_);
      return grpc::Status::OK;  // no clips: nothing to answer
    }
    watch.Touch();
    if (!msg.has_header()) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                       msg.has_chunk() ? "the first message must be a header, not a chunk"
                                       : "the first message has neither a header nor a chunk");
    }
    const std::size_t max_clips = static_cast<std::size_t>(std::max(1, limits_.max_batch_clips));
    std::vector<Slot> slots;
    std::vector<NewClip> clips;            // clips[i] belongs to slots[i]
    std::deque<UploadMemory::Hold> holds;  // holds[i]: what clips[i] holds (upload_memory.h)
    std::int64_t group_bytes = 0;
    int next_index = 0;  // request-stream index of slots[0]
    bool more = true;    // msg holds the header of the next clip
    while (more) {
      Slot& slot = slots.emplace_back();
      NewClip& clip = clips.emplace_back();
      UploadMemory::Hold& hold = holds.emplace_back(upload_memory_);
      slot.header = std::move(*msg.mutable_header());
      more = false;
      ClipBytes bytes;
      slot.error = DeclareClipSize(slot.header.size_bytes(), limits_.max_clip_bytes, hold, bytes);
      // The idle clock runs only while the server waits in Read (stream_watchdog.h).
      for (watch.Touch(); stream->Read(&msg); watch.Touch()) {
        if (msg.has_header()) {
          more = true;
          break;
        }
        if (!msg.has_chunk()) {
          return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                           "a message with neither header nor chunk");
        }
        if (!slot.error.ok()) continue;  // refused: the rest of its bytes are read and dropped
        const std::size_t chunk_bytes = msg.chunk().size();
        if (grpc::Status admitted = AdmitChunk(bytes, chunk_bytes, limits_.max_clip_bytes, hold);
            !admitted.ok()) {
          // This clip only is refused: the others of the group, and later ones, go on.
          slot.error = std::move(admitted);
          bytes.Clear();
          hold.Release();
          continue;
        }
        // A small clip is one chunk: never copied.
        if (grpc::Status kept = KeepChunk(bytes, *msg.mutable_chunk(), repo_, limits_);
            !kept.ok()) {
          slot.error = std::move(kept);
          bytes.Clear();
          hold.Release();
        }
      }
      // Read() also ends on cancellation: the group is a prefix, never stored.
      if (more ? CallCut(ctx) : StreamEndedCut(ctx, bytes)) {
        return StreamCut(ctx, watch, watchdog_);
      }
      if (slot.error.ok()) slot.error = CheckClipBytes(bytes);
      ReceivedClip received;
      const auto clip_bytes = static_cast<std::int64_t>(bytes.size());
      if (slot.error.ok()) slot.error = TakeReceived(bytes, &received);
      if (slot.error.ok()) {
        slot.spill_dir = KeepReceived(std::move(received), clip);
        // Spooled or not, a large clip ends its group.
        group_bytes += clip_bytes;
      } else {
        bytes.Clear();
        hold.Release();
      }
      if (more && slots.size() < max_clips && group_bytes < limits_.max_batch_bytes) continue;

      // Parse and analyze the group in parallel; then store its good clips in one transaction.
      upload_pool_.RunAll(slots.size(), [&](std::size_t i) {
        if (!slots[i].error.ok()) return;
        try {
          NewClip& clip = clips[i];
          // Hashed once: PutClips uses it too.
          clip.id = clip.spooled_source != nullptr ? ContentIdOfSpool(*clip.spooled_source)
                                                   : ContentId(clip.source);
          // One thread a clip: the group's clips already fill upload_threads. Names are unique
          // against the library here, within the group below.
          slots[i].error =
              PrepareAndStage(slots[i].header, clip, holds[i], Parallelism{}, slots[i].spill_dir);
        } catch (const std::exception& e) {
          slots[i].error =
              GrpcError(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
        }
      });
      if (ctx->IsCancelled()) return Cancelled(ctx);
      std::map<std::string, std::string, std::less<>> group_names;  // name -> id, earlier clips
      for (std::size_t i = 0; i < slots.size(); ++i) {
        if (!slots[i].error.ok()) continue;
        auto [at, inserted] = group_names.emplace(clips[i].name, clips[i].id);
        if (!inserted && at->second != clips[i].id) {
          slots[i].error =
              GrpcError(grpc::StatusCode::ALREADY_EXISTS,
                        "name: an earlier clip of this call is named \"" + clips[i].name + "\" (" +
                            ShortId(at->second) + "); clip names are unique: choose another name");
        }
      }
      std::vector<NewClip> good;
      std::vector<std::size_t> good_slot;
      for (std::size_t i = 0; i < slots.size(); ++i) {
        if (!slots[i].error.ok()) continue;
        good.push_back(std::move(clips[i]));
        good_slot.push_back(i);
      }
      clips.clear();  // the bad ones' bytes
      // A call cancelled while its group is written stores nothing of the group (asked right
      // before the COMMIT).
      std::vector<Result<PutResult>> put = repo_.PutClips(good, CancelCheckOf(ctx));
      good.clear();  // the stored bytes: only the answers are kept from here
      holds.clear();
      for (const Result<PutResult>& r : put) {
        if (!r.ok() && r.status().code() == StatusCode::kCancelled) return Cancelled(ctx);
      }
      bool created = false;
      std::vector<v1::UploadClipsResponse> answers(slots.size());
      for (std::size_t k = 0; k < put.size(); ++k) {
        v1::UploadClipsResponse& out = answers[good_slot[k]];
        if (!put[k].ok()) {
          slots[good_slot[k]].error = ToGrpcStatus(put[k].status());
          continue;
        }
        created = created || put[k]->created;
        out.set_id(put[k]->id);
        out.set_created(put[k]->created);
        if (put[k]->info) {
          ToProto(*put[k]->info, out.mutable_clip());
        } else {
          // A backend that does not return the metadata with the put: read it back.
          auto stored = repo_.GetClip(put[k]->id);
          if (!stored.ok()) return ToGrpcStatus(stored.status());
          ToProto(stored->info, out.mutable_clip());
        }
      }
      if (created) ranking_.Invalidate();  // once per group
      for (std::size_t i = 0; i < slots.size(); ++i) {
        v1::UploadClipsResponse& out = answers[i];
        out.set_index(next_index + static_cast<int>(i));
        out.set_name(slots[i].header.name());
        if (!slots[i].error.ok()) SetError(slots[i].error, &out);
        if (!stream->Write(out)) return Cancelled(ctx);
      }
      next_index += static_cast<int>(slots.size());
      slots.clear();
      group_bytes = 0;
      watch.Touch();  // the idle clock counts the client's silence, not the server's work
    }
    return grpc::Status::OK;
  });
}

}  // namespace motiondb::server
