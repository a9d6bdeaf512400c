// GetPoses: world joint positions per frame from the engine's forward kinematics, for viewers.
#include <cstring>

#include "engine/kinematics.h"
#include "server/service_support.h"

namespace motiondb::server {

namespace {

constexpr int kMaxPoseChannels = 64;

// Appends the float32 little-endian bytes of v (the host is little-endian: x86-64, aarch64).
void AppendFloat(std::string& out, double v) {
  const float f = static_cast<float>(v);
  char b[sizeof f];
  std::memcpy(b, &f, sizeof f);
  out.append(b, sizeof f);
}

}  // namespace

grpc::Status MotionDbService::GetPoses(Ctx* ctx, const v1::GetPosesRequest* request,
                                       v1::GetPosesResponse* response) {
  return Call("GetPoses", ctx, [&]() -> grpc::Status {
    if (request->first_frame() < 0) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "first_frame must be >= 0");
    }
    if (request->frame_count() < 0) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "frame_count must be >= 0");
    }
    if (request->stride() < 0) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "stride must be >= 0");
    }
    if (request->channels_size() > kMaxPoseChannels) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                       "at most " + std::to_string(kMaxPoseChannels) + " channels");
    }
    // The clip: decoded from the blend cache (stored clips never change) or parsed from bytes.
    std::shared_ptr<const CachedClip> cached;
    Clip parsed;
    const Clip* clip = nullptr;
    if (request->source_case() == v1::GetPosesRequest::kClipId) {
      const std::string& id = request->clip_id();  // a clip handle is resolved here
      auto info = repo_.GetClip(id);
      if (!info.ok()) return ToGrpcStatus(info.status(), "clip_id");
      ToProto(info->info, response->mutable_clip());
      auto got = blend_cache_.Get(repo_, id);
      if (!got.ok()) return ToGrpcStatus(got.status(), "clip_id");
      cached = std::move(got).value();
      clip = &cached->clip;
    } else if (request->source_case() == v1::GetPosesRequest::kBvh) {
      auto read = ReadBvh(request->bvh(), ReaderLimits());
      if (!read.ok()) return ToGrpcStatus(read.status(), "bvh");
      parsed = std::move(read).value();
      clip = &parsed;
    } else {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "set clip_id or bvh");
    }
    const Skeleton& skeleton = clip->skeleton;
    const int frames = clip->motion.frames;
    const int first = request->first_frame();
    const int stride = request->stride() == 0 ? 1 : request->stride();
    if (first >= frames) {
      return GrpcError(grpc::StatusCode::INVALID_ARGUMENT, "first_frame " + std::to_string(first) +
                                                               " is past the clip's last frame " +
                                                               std::to_string(frames - 1));
    }
    for (int c : request->channels()) {
      if (c < 0 || c >= skeleton.channel_count) {
        return GrpcError(grpc::StatusCode::INVALID_ARGUMENT,
                         "channel " + std::to_string(c) + " is not in 0.." +
                             std::to_string(skeleton.channel_count - 1));
      }
    }
    const int available = (frames - 1 - first) / stride + 1;
    const int count =
        request->frame_count() == 0 ? available : std::min(available, request->frame_count());

    int end_sites = 0;
    for (const Joint& j : skeleton.joints) end_sites += static_cast<int>(j.end_sites.size());
    const int points = static_cast<int>(skeleton.joints.size()) + end_sites;
    const std::int64_t frame_bytes =
        12ll * points + 4ll * request->channels_size() + 16;  // + a little per-frame overhead
    const std::int64_t room = limits_.max_message_bytes - kMessageOverheadBytes;
    if (frame_bytes * count > room) {
      return GrpcError(grpc::StatusCode::RESOURCE_EXHAUSTED,
                       std::to_string(count) + " frames of " + std::to_string(points) +
                           " points exceed the message cap; ask for frame_count <= " +
                           std::to_string(room / frame_bytes) + " or a larger stride");
    }

    for (const Joint& j : skeleton.joints) {
      response->add_joint_names(j.name);
      response->add_parents(j.parent);
    }
    for (int j = 0; j < static_cast<int>(skeleton.joints.size()); ++j) {
      for (std::size_t e = 0; e < skeleton.joints[j].end_sites.size(); ++e) {
        response->add_parents(j);
      }
    }
    response->set_joint_count(static_cast<int>(skeleton.joints.size()));
    response->set_end_site_count(end_sites);
    response->set_total_frames(frames);
    response->set_frame_time(clip->motion.frame_time);
    response->set_first_frame(first);
    response->set_stride(stride);
    response->set_frame_count(count);
    response->set_root_joint(MovingRootJoint(*clip));
    for (int c : request->channels()) {
      std::string name = "?";
      for (const Joint& j : skeleton.joints) {
        const int k = c - j.first_channel;
        if (k >= 0 && k < static_cast<int>(j.channels.size())) {
          name = j.name + "." + ChannelName(j.channels[k]);
        }
      }
      response->add_channel_names(name);
    }

    std::string* out = response->mutable_positions();
    out->reserve(static_cast<std::size_t>(count) * points * 12);
    response->mutable_channel_values()->Reserve(count * request->channels_size());
    WorldPose pose;
    for (int i = 0; i < count; ++i) {
      if (i % 256 == 0 && ctx->IsCancelled()) return Cancelled(ctx);
      const int f = first + i * stride;
      const auto row = clip->motion.frame(f);
      ComputeWorldPose(skeleton, row, pose);
      for (const Vec3& p : pose.joint_positions) {
        for (double v : p) AppendFloat(*out, v);
      }
      for (const Vec3& p : pose.end_site_positions) {
        for (double v : p) AppendFloat(*out, v);
      }
      for (int c : request->channels()) response->add_channel_values(static_cast<float>(row[c]));
    }
    return grpc::Status::OK;
  });
}

}  // namespace motiondb::server
