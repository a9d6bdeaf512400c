// Rotation math for BVH joints: quaternions, Euler channel composition, rotation vectors.
// Angles in and out are degrees. Quaternions are unit, (w, x, y, z), and act on column vectors.
#pragma once

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "engine/clip.h"
#include "engine/parallel.h"
#include "engine/smoothed_motion.h"

namespace motiondb {

struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};

Quat Multiply(const Quat& a, const Quat& b);      // a * b: apply b first, then a
Quat Conjugate(const Quat& q);                    // the inverse of a unit quaternion
Quat AxisAngleDegrees(int axis, double degrees);  // axis 0 = x, 1 = y, 2 = z
Vec3 Rotate(const Quat& q, const Vec3& v);

// The local rotation of `joint` in one frame row: its rotation channels composed in the order
// they appear on the CHANNELS line (R = R_first * R_second * R_third). Identity if none.
Quat JointRotation(const Skeleton& skeleton, int joint, std::span<const double> frame_row);
// JointRotation of every joint of one frame row, into out (out.size() == skeleton.joints.size()).
void JointRotations(const Skeleton& skeleton, std::span<const double> frame_row,
                    std::span<Quat> out);

// JointRotations of one frame row computed by the SIMD kernels of RotationBlocks: the numbers a
// RotationBlocks gives for that row, bit for bit (out.size() == skeleton.joints.size()).
void LaneJointRotations(const Skeleton& skeleton, std::span<const double> frame_row,
                        std::span<Quat> out);

// The local rotation of every joint in each frame of a motion, and each frame's step: the
// rotation from the previous frame's to this one's, conj(q(f-1)) * q(f), as a rotation vector
// (RotationVectorDegrees). Computed kFrames frames at a time with SIMD lanes over the frames
// (rotation_simd.h: half-angle sin/cos of every rotation channel, the composition in CHANNELS
// order, the step and its rotation vector), which is what the analysis spends most of its time
// on. The numbers agree with JointRotation and RotationVectorDegrees(Multiply(Conjugate(p), q))
// within a few ULP, not bit for bit (docs/method.md, implementation notes); a block's numbers
// depend only on its frames (and the one before), so blocks may be computed in any order and on
// any thread. The step of frame 0, of a joint without rotation channels and of a joint whose
// rotation is the same as in the previous frame is exactly 0.
//
// With parallel.threads > 1 and at least two parallel.min_chunk_frames of motion, threads - 1
// helper threads compute the blocks after the one last asked for ahead of time, for a reader
// that asks for them in order (0, 1, 2, ...), and the reader computes the next of them itself
// rather than wait; a block asked for out of order is computed on the caller's thread. The
// numbers are the same either way.
//
// From a SmoothedMotion, the rotations are those of its smoothed rows, which each block
// computes for its own frames (a few rows per thread, never the whole smoothed motion) and
// keeps for the reader (row()). Given `joints` (not empty), only their rotations and steps are
// computed (the same numbers); every other joint reads as the identity with zero steps.
//
// Keeps references to `skeleton` and `rows` (or `motion`, or `smoothed`), which must outlive it;
// the motion must match the skeleton's channel layout (Analyze checks it). One reader: Compute and
// the accessors are not to be called from several threads at once.
class RotationBlocks {
 public:
  static constexpr int kFrames = 64;

  RotationBlocks(const Skeleton& skeleton, const MotionRows& rows,
                 const Parallelism& parallel = {});
  RotationBlocks(const Skeleton& skeleton, const Motion& motion, const Parallelism& parallel = {});
  RotationBlocks(const Skeleton& skeleton, const SmoothedMotion& smoothed,
                 const Parallelism& parallel = {}, std::span<const int> joints = {});
  ~RotationBlocks();  // stops and joins the helpers
  RotationBlocks(const RotationBlocks&) = delete;
  RotationBlocks& operator=(const RotationBlocks&) = delete;
  int block_count() const { return (frames_ + kFrames - 1) / kFrames; }
  // Makes block b, frames [b * kFrames, min(frames, (b + 1) * kFrames)), the one the accessors
  // read.
  void Compute(int block);
  int first_frame() const { return cur_->first; }
  int frame_count() const { return cur_->count; }

  // Of frame first_frame() + i, 0 <= i < frame_count():
  Quat rotation(int joint, int i) const {
    const double* q = cur_->quat.data() + Offset(joint, 0) + i + 1;
    return {q[0], q[stride_], q[2 * stride_], q[3 * stride_]};
  }
  void Rotations(int i, std::span<Quat> out) const;  // every joint's (out.size() == joints)
  // Component c (0 w, 1 x, 2 y, 3 z) of `joint`'s rotation in frames first_frame() + i for i in
  // [0, kFrames) at once (values past frame_count() are to be ignored), for SIMD lanes.
  const double* rotation_lanes(int joint, int component) const {
    return cur_->quat.data() + Offset(joint, component) + 1;
  }
  Vec3 step(int joint, int i) const {
    const double* s = cur_->step.data() + Offset(joint, 0) + i;
    return {s[0], s[stride_], s[2 * stride_]};
  }
  double step_angle(int joint, int i) const { return cur_->step[Offset(joint, 3) + i]; }
  // The sums over the block's frames of |step| per axis (in a fixed order).
  const Vec3& step_amount(int joint) const { return cur_->amount[joint]; }
  // The motion row the rotations of frame first_frame() + i come from (the smoothed one from a
  // SmoothedMotion), -1 <= i < frame_count(); i = -1 is the frame before the block (frame 0
  // itself for block 0).
  std::span<const double> row(int i) const {
    return {RowOf(*cur_, std::max(cur_->first + i, 0)), static_cast<std::size_t>(channels_)};
  }

 private:
  // One block's buffers; lanes along frames, stride_ values per channel or component.
  struct Block {
    int first = 0, count = 0;
    std::vector<double> degrees, sin, cos;      // per rotation channel
    std::vector<const double*> sin_of, cos_of;  // per rotation channel, into sin and cos
    std::vector<double> quat;  // per joint: w, x, y, z (lane 0: the frame before the block)
    std::vector<double> step;  // per joint: x, y, z, angle
    std::vector<Vec3> amount;  // per joint
    // The (smoothed) rows of frames [rows_first, first + count): at row_data, which is `rows`
    // or the input's own memory.
    int rows_first = 0;
    const double* row_data = nullptr;
    std::vector<double> rows;
  };
  RotationBlocks(const Skeleton& skeleton, const MotionRows& rows, const SmoothedMotion* smoothed,
                 const Parallelism& parallel, std::span<const int> joints);
  std::size_t Offset(int joint, int component) const {
    return (static_cast<std::size_t>(joint) * 4 + component) * stride_;
  }
  const double* RowOf(const Block& b, int frame) const {
    return b.row_data + static_cast<std::size_t>(frame - b.rows_first) * channels_;
  }
  void Init(const Skeleton& skeleton, const Parallelism& parallel, std::span<const int> joints);
  void Allocate(Block& b) const;
  // Reads only the layout and the motion, and moves `cursor` (when smoothing).
  void ComputeInto(int block, Block& out, SmoothedMotion::Cursor& cursor) const;
  // Computes the next block no helper has taken yet into its ring slot, if one is free
  // (mu_ held by `lock`, released meanwhile); false when there is none.
  bool TakeNext(std::unique_lock<std::mutex>& lock, SmoothedMotion::Cursor& cursor);
  void Help(SmoothedMotion::Cursor& cursor);  // a helper thread's loop

  std::optional<InMemoryRows> own_rows_;  // for the Motion constructor
  const MotionRows& rows_;
  const SmoothedMotion* smoothed_ = nullptr;  // null: the rows are rows_' own
  int frames_ = 0;
  int channels_ = 0;
  std::size_t stride_ = 0;          // lanes per array: the frame before, the block's, padding
  std::vector<int> column_;         // per rotation channel, its column in a row
  std::vector<int> axis_;           // per rotation channel, 0 x 1 y 2 z
  std::vector<int> first_channel_;  // per joint + 1: its range in column_
  Block own_;                       // computed on the caller's thread
  const Block* cur_ = &own_;
  SmoothedMotion::Cursor own_cursor_;  // the caller's place in the smoothed motion
  std::vector<SmoothedMotion::Cursor> helper_cursors_;
  // Read ahead by the helpers: block b in ring_[b % ring_.size()] once ready_ says so.
  std::vector<std::unique_ptr<Block>> ring_;
  std::vector<int> ready_;  // per slot, the block it holds (-1: none yet)
  int reading_ = -1;        // the last block asked for in order
  int next_ = 0;            // the next block a helper takes
  bool stop_ = false;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::jthread> helpers_;  // last: joined before the rest is destroyed
};

// Rotation vector (axis * angle, degrees) of q, using the shortest arc (sign chosen so w >= 0);
// the angle is in [0, 180].
Vec3 RotationVectorDegrees(const Quat& q);

// The value of `degrees` shifted by a whole number of turns into (-180, 180].
double WrapDegrees(double degrees);

}  // namespace motiondb
