// Clip storage RPCs: UploadClip, GetClip, ListClips, DeleteClip, DownloadClip.
#include <atomic>
#include <future>

#include "engine/kinematics.h"
#include "server/clip_handle.h"
#include "server/service_support.h"
#include "server/text_validation.h"
#include "storage/content_id.h"
#include "storage/source_codec.h"

namespace motiondb::server {

grpc::Status MotionDbService::UploadClip(Ctx* ctx,
                                         grpc::ServerReader<v1::UploadClipRequest>* reader,
                                         v1::UploadClipResponse* response) {
  return Call("UploadClip", ctx, [&]() -> grpc::Status {
    v1::UploadHeader header;
    NewClip clip;
    UploadMemory::Hold hold(upload_memory_);  // given back when the call ends
    ContentHasher id;  // hashed as the chunks arrive, once: PutClip uses it too
    ReceivedClip received;
    grpc::Status read =
        ReadClipStream(ctx, reader, watchdog_, repo_, limits_, hold, &header, &received, &id);
    if (!read.ok()) return read;
    const std::string spill_dir = KeepReceived(std::move(received), clip);
    clip.id = id.Finish();
    if (clip.id.empty()) return GrpcError(grpc::StatusCode::INTERNAL, "SHA-256 failed");
    grpc::Status prepared = PrepareAndStage(header, clip, hold, clip_parallel_, spill_dir);
    if (!prepared.ok()) return prepared;
    // A deadline that passed (or a client that left) while the clip was parsed and analyzed:
    // nothing is stored for a call its client has already seen fail.
    if (ctx->IsCancelled()) return Cancelled(ctx);
    // And one that passes while the clip is written: storage asks right before its COMMIT.
    auto put = repo_.PutClip(clip, CancelCheckOf(ctx));
    if (!put.ok()) return WriteStatus(ctx, put.status());
    if (put->created) ranking_.Invalidate();
    response->set_id(put->id);
    response->set_created(put->created);
    if (put->info) {
      ToProto(*put->info, response->mutable_clip());
      return grpc::Status::OK;
    }
    // A backend that does not return the metadata with the put: read it back.
    auto stored = repo_.GetClip(put->id);
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    ToProto(stored->info, response->mutable_clip());
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::ParseUpload(std::string_view text, const MappedFile* spooled,
                                          const std::string& spill_dir, UploadMemory::Hold& hold,
                                          const Parallelism& parallel, Clip* clip,
                                          std::unique_ptr<MotionSpill>* spill) const {
  if (spooled != nullptr) {
    auto made = MotionSpill::Create(spill_dir);
    if (!made.ok()) return ToGrpcStatus(made.status(), "spooling the upload");
    *spill = std::move(made).value();
  }
  auto parsed = spooled != nullptr
                    ? ReadBvh(*spooled, ReaderLimits(&hold, true), parallel, spill->get())
                    : ReadBvh(text, ReaderLimits(&hold), parallel);
  if (!parsed.ok()) return ToGrpcStatus(parsed.status());
  *clip = std::move(parsed).value();
  return grpc::Status::OK;
}

grpc::Status MotionDbService::PrepareUpload(const v1::UploadHeader& header, NewClip& clip,
                                            UploadMemory::Hold& hold, const Parallelism& parallel,
                                            const std::string& spill_dir) const {
  if (auto bad = ValidateClipName("name", header.name()); !bad.ok()) return bad;
  if (auto bad = ValidateTagValues(header.tags()); !bad.ok()) return bad;
  auto options = FromProto(header.settings());
  if (!options.ok()) return ToGrpcStatus(options.status());
  std::unique_ptr<MotionSpill> spill;
  if (grpc::Status parsed = ParseUpload(clip.source, clip.spooled_source, spill_dir, hold, parallel,
                                        &clip.clip, &spill);
      !parsed.ok()) {
    return parsed;
  }
  const InMemoryRows held(clip.clip.motion, &limits_.spool_dir);
  const MotionRows& rows = spill ? static_cast<const MotionRows&>(*spill) : held;
  // The stored signature always uses the default settings (the one similarity search
  // compares by default); other settings are stored beside it.
  auto signature = motiondb::Analyze(clip.clip, rows, AnalysisOptions{}, parallel);
  if (!signature.ok()) return ToGrpcStatus(signature.status());
  clip.signature = std::move(signature).value();
  clip.name = header.name();
  for (const auto& [k, v] : header.tags()) clip.tags[k] = v;
  if (!IsDefault(*options)) {
    // Stored in the same transaction as the clip, so the upload stays all or nothing.
    auto extra = motiondb::Analyze(clip.clip, rows, *options, parallel);
    if (!extra.ok()) return ToGrpcStatus(extra.status());
    clip.extra_signatures.push_back(std::move(extra).value());
  }
  return grpc::Status::OK;
}

grpc::Status MotionDbService::PrepareAndStage(const v1::UploadHeader& header, NewClip& clip,
                                              UploadMemory::Hold& hold, const Parallelism& parallel,
                                              const std::string& spill_dir) const {
  // bad_clip outlives staging, whose destructor waits for the thread that reads it.
  std::atomic<bool> bad_clip{false};
  std::future<std::unique_ptr<StagedSource>> staging;
  if (clip.spooled_source == nullptr && clip.source.size() >= kStagedSourceMinBytes) {
    staging = std::async(std::launch::async, [this, &clip, &bad_clip] {
      return repo_.StageSource(clip.id, clip.source, [&bad_clip] { return bad_clip.load(); });
    });
  }
  grpc::Status status = PrepareUpload(header, clip, hold, parallel, spill_dir);
  if (status.ok()) {
    if (Status taken = CheckNameFree(repo_, clip.name, clip.id); !taken.ok()) {
      status = ToGrpcStatus(taken, "name");
    }
  }
  bad_clip = !status.ok();
  if (staging.valid()) clip.staged_source = staging.get();
  return status;
}

grpc::Status MotionDbService::GetClip(Ctx* ctx, const v1::GetClipRequest* request,
                                      v1::GetClipResponse* response) {
  return Call("GetClip", ctx, [&]() -> grpc::Status {
    auto ref = ResolveClipHandle(repo_, request->id(), "id");
    if (!ref.ok()) return ToGrpcStatus(ref.status());
    auto stored = repo_.GetClip(ref->id);
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    ToProto(stored->info, response->mutable_clip());
    if (request->include_signature()) {
      ToProto(stored->signature, response->mutable_signature());
      // The character's height is measured on the pose, not stored with the signature.
      auto data = repo_.GetClipData(ref->id);
      if (!data.ok()) return ToGrpcStatus(data.status());
      response->mutable_signature()->set_character_height(CharacterHeight(*data));
    }
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::ListClips(Ctx* ctx, const v1::ListClipsRequest* request,
                                        v1::ListClipsResponse* response) {
  return Call("ListClips", ctx, [&]() -> grpc::Status {
    if (auto bad = ValidateNamePrefix(request->name_prefix()); !bad.ok()) return bad;
    if (request->tags_size() > static_cast<int>(kMaxTagFilters)) {
      // Each filter is one more term of the query (SQLite's expression depth ends near 1000),
      // and no clip has more tags than this: a longer filter could match nothing.
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                       "tags: at most " + std::to_string(kMaxTagFilters) +
                           " tag filters (a clip has at most that many tags), got " +
                           std::to_string(request->tags_size()));
    }
    if (auto bad = ValidateTagValues(request->tags()); !bad.ok()) return bad;
    if (auto bad = ValidatePageToken(request->page_token()); !bad.ok()) return bad;
    motiondb::ListClipsRequest req;
    req.page_size = request->page_size();
    req.page_token = request->page_token();
    req.filter.name_prefix = request->name_prefix();
    for (const auto& [k, v] : request->tags()) req.filter.tags[k] = v;
    req.include_total = request->include_total();
    auto page = repo_.ListClips(req);
    if (!page.ok()) return ToGrpcStatus(page.status());
    for (const auto& info : page->clips) ToProto(info, response->add_clips());
    response->set_next_page_token(page->next_page_token);
    if (page->total_clips)
      response->set_total_clips(static_cast<std::uint64_t>(*page->total_clips));
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::DeleteClip(Ctx* ctx, const v1::DeleteClipRequest* request,
                                         v1::DeleteClipResponse*) {
  return Call("DeleteClip", ctx, [&]() -> grpc::Status {
    auto ref = ResolveClipHandle(repo_, request->id(), "id");
    if (!ref.ok()) return ToGrpcStatus(ref.status());
    if (!request->force()) {
      auto children = repo_.FindChildClips(ref->id, kMaxListedCandidates + 1);
      if (!children.ok()) return ToGrpcStatus(children.status());
      if (!children->empty()) {
        std::string list;
        const std::size_t shown = std::min<std::size_t>(children->size(), kMaxListedCandidates);
        for (std::size_t i = 0; i < shown; ++i) {
          list += (i ? ", " : "") + ShortId((*children)[i].id) + " (" + (*children)[i].name + ")";
        }
        if (children->size() > shown) list += ", and more";
        return GrpcError(grpc::StatusCode::FAILED_PRECONDITION,
                         "clip " + ShortId(ref->id) + " is a parent of stored blends: " + list +
                             "; delete with force to delete it anyway (the blends are kept)");
      }
    }
    Status deleted = repo_.DeleteClip(ref->id);
    if (deleted.ok()) ranking_.Invalidate();
    return ToGrpcStatus(deleted);
  });
}

grpc::Status MotionDbService::DownloadClip(Ctx* ctx, const v1::DownloadClipRequest* request,
                                           grpc::ServerWriter<v1::DownloadClipResponse>* writer) {
  return Call("DownloadClip", ctx, [&]() -> grpc::Status {
    if (request->chunk_bytes() < 0) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "chunk_bytes must be >= 0");
    }
    auto ref = ResolveClipHandle(repo_, request->id(), "id");
    if (!ref.ok()) return ToGrpcStatus(ref.status());
    auto stored = repo_.GetClip(ref->id);
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    std::int64_t chunk = request->chunk_bytes() > 0 ? request->chunk_bytes() : kDefaultChunkBytes;
    // The floor: a message per few bytes costs the server a call's overhead per few bytes.
    chunk = std::max(chunk, kMinDownloadChunkBytes);
    chunk = std::min(chunk, limits_.max_message_bytes - kMessageOverheadBytes);
    const std::int64_t size = stored->info.byte_size;
    // A source small enough to be stored compressed (storage/source_codec.h) is read, and so
    // decompressed, once for the whole call; a larger one is stored raw and read a chunk at a
    // time, so memory stays one chunk.
    std::string whole;
    const bool read_once = size <= static_cast<std::int64_t>(kMaxCompressedSourceBytes);
    if (read_once) {
      auto all = repo_.ReadClipSource(ref->id, 0, std::max<std::int64_t>(size, 1));
      if (!all.ok()) return ToGrpcStatus(all.status());
      whole = std::move(all).value();
      if (static_cast<std::int64_t>(whole.size()) < size) {
        return GrpcError(grpc::StatusCode::INTERNAL, "stored source shorter than its size");
      }
    }
    std::int64_t offset = 0;
    bool first = true;
    while (first || offset < size) {
      if (ctx->IsCancelled()) return Cancelled(ctx);
      std::string part;
      if (read_once) {
        part = whole.substr(static_cast<std::size_t>(offset), static_cast<std::size_t>(chunk));
      } else {
        auto read = repo_.ReadClipSource(ref->id, offset, chunk);
        if (!read.ok()) return ToGrpcStatus(read.status());
        part = std::move(read).value();
      }
      if (part.empty() && offset < size) {
        return GrpcError(grpc::StatusCode::INTERNAL, "stored source shorter than its size");
      }
      v1::DownloadClipResponse msg;
      if (first) ToProto(stored->info, msg.mutable_clip());
      offset += static_cast<std::int64_t>(part.size());
      msg.set_chunk(std::move(part));
      if (!writer->Write(msg)) return Cancelled(ctx);
      first = false;
    }
    return grpc::Status::OK;
  });
}

}  // namespace motiondb::server
