// Analysis RPCs: Analyze (stateless) and RecommendEdits (stored clip).
#include "engine/kinematics.h"
#include "server/clip_handle.h"
#include "server/service_support.h"

namespace motiondb::server {

grpc::Status MotionDbService::Analyze(Ctx* ctx, grpc::ServerReader<v1::AnalyzeRequest>* reader,
                                      v1::AnalyzeResponse* response) {
  return Call("Analyze", ctx, [&]() -> grpc::Status {
    v1::AnalyzeHeader header;
    ReceivedClip bytes;
    UploadMemory::Hold hold(upload_memory_);  // given back when the call ends
    grpc::Status read =
        ReadClipStream(ctx, reader, watchdog_, repo_, limits_, hold, &header, &bytes);
    if (!read.ok()) return read;
    auto options = FromProto(header.settings());
    if (!options.ok()) return ToGrpcStatus(options.status());
    Clip clip;
    std::unique_ptr<MotionSpill> spill;  // a spooled clip's rows (ParseUpload)
    if (grpc::Status parsed =
            ParseUpload(bytes.bytes, bytes.mapped(), bytes.spool ? bytes.spool->dir() : "", hold,
                        clip_parallel_, &clip, &spill);
        !parsed.ok()) {
      return parsed;
    }
    bytes = {};  // the text is no longer needed
    const InMemoryRows held(clip.motion, &limits_.spool_dir);
    const MotionRows& rows = spill ? static_cast<const MotionRows&>(*spill) : held;
    auto signature = motiondb::Analyze(clip, rows, *options, clip_parallel_);
    if (!signature.ok()) return ToGrpcStatus(signature.status());
    ToProto(*signature, response->mutable_signature());
    // The character's height is measured on frame 0's pose: of a spilled clip, a one-frame
    // copy with that row.
    if (spill) {
      std::vector<double> scratch;
      const double* row0 = spill->Read(0, 1, scratch);
      clip.motion.frames = 1;
      clip.motion.values.assign(row0, row0 + clip.motion.channels);
    }
    response->mutable_signature()->set_character_height(CharacterHeight(clip));
    response->set_joints(static_cast<int>(clip.skeleton.joints.size()));
    response->set_channels(clip.skeleton.channel_count);
    return grpc::Status::OK;
  });
}

grpc::Status MotionDbService::RecommendEdits(Ctx* ctx, const v1::RecommendEditsRequest* request,
                                             v1::RecommendEditsResponse* response) {
  return Call("RecommendEdits", ctx, [&]() -> grpc::Status {
    auto ref = ResolveClipHandle(repo_, request->id(), "id");
    if (!ref.ok()) return ToGrpcStatus(ref.status());
    auto stored = repo_.GetClip(ref->id);
    if (!stored.ok()) return ToGrpcStatus(stored.status());
    const Signature& sig = stored->signature;
    ToProto(stored->info, response->mutable_clip());
    const auto& g = sig.grouping;
    // A clip without motion has no major group (grouping.h kNoMotionEnergy): no joint lists,
    // the recommendation says why.
    const std::size_t listed = sig.HasMotion() ? sig.joint_names.size() : 0;
    for (std::size_t j = 0; j < listed && j < g.cluster_of_joint.size(); ++j) {
      if (g.cluster_of_joint[j] == 0) {
        response->add_major_joints(sig.joint_names[j]);
      } else {
        auto* m = response->add_minor_joints();
        m->set_name(sig.joint_names[j]);
        m->set_cluster(g.cluster_of_joint[j]);
        m->set_energy(j < sig.joints.size() ? sig.joints[j].energy : 0.0);
        if (j < g.limits.size()) ToProto(g.limits[j], m->mutable_limit());
      }
    }
    response->set_recommendation(RecommendationText(sig));
    return grpc::Status::OK;
  });
}

}  // namespace motiondb::server
