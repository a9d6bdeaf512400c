#include "engine/rotation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "engine/rotation_simd.h"

namespace motiondb {

namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
}  // namespace

Quat Multiply(const Quat& a, const Quat& b) {
  return {
      a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
      a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

Quat Conjugate(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }

Quat AxisAngleDegrees(int axis, double degrees) {
  const double half = 0.5 * degrees * kDegToRad;
  Quat q{std::cos(half), 0, 0, 0};
  const double s = std::sin(half);
  if (axis == 0) q.x = s;
  if (axis == 1) q.y = s;
  if (axis == 2) q.z = s;
  return q;
}

Vec3 Rotate(const Quat& q, const Vec3& v) {
  // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
  const double ux = q.x, uy = q.y, uz = q.z;
  const double cx = uy * v[2] - uz * v[1];
  const double cy = uz * v[0] - ux * v[2];
  const double cz = ux * v[1] - uy * v[0];
  const double ccx = uy * cz - uz * cy;
  const double ccy = uz * cx - ux * cz;
  const double ccz = ux * cy - uy * cx;
  return {v[0] + 2 * (q.w * cx + ccx), v[1] + 2 * (q.w * cy + ccy), v[2] + 2 * (q.w * cz + ccz)};
}

Quat JointRotation(const Skeleton& skeleton, int joint, std::span<const double> frame_row) {
  const Joint& j = skeleton.joints[joint];
  Quat q;
  for (std::size_t k = 0; k < j.channels.size(); ++k) {
    const ChannelType c = j.channels[k];
    if (!IsRotation(c)) continue;
    q = Multiply(q, AxisAngleDegrees(AxisOf(c), frame_row[j.first_channel + k]));
  }
  return q;
}

void JointRotations(const Skeleton& skeleton, std::span<const double> frame_row,
                    std::span<Quat> out) {
  for (std::size_t i = 0; i < skeleton.joints.size(); ++i) {
    out[i] = JointRotation(skeleton, static_cast<int>(i), frame_row);
  }
}

void LaneJointRotations(const Skeleton& skeleton, std::span<const double> frame_row,
                        std::span<Quat> out) {
  // The row in lane 0 of each array; a lane's numbers depend on that lane alone.
  constexpr std::size_t m = simd::kLaneMultiple;
  std::vector<double> degrees, sin, cos, q(4 * m);
  std::vector<int> axes;
  std::vector<const double*> sin_of, cos_of;
  for (std::size_t i = 0; i < skeleton.joints.size(); ++i) {
    const Joint& j = skeleton.joints[i];
    out[i] = Quat{};
    axes.clear();
    degrees.clear();
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      if (!IsRotation(j.channels[k])) continue;
      axes.push_back(AxisOf(j.channels[k]));
      degrees.resize(degrees.size() + m, 0.0);
      degrees[degrees.size() - m] = frame_row[j.first_channel + k];
    }
    if (axes.empty()) continue;
    sin.resize(degrees.size());
    cos.resize(degrees.size());
    simd::HalfAngleSinCos(degrees.data(), degrees.size(), sin.data(), cos.data());
    sin_of.clear();
    cos_of.clear();
    for (std::size_t r = 0; r < axes.size(); ++r) {
      sin_of.push_back(sin.data() + r * m);
      cos_of.push_back(cos.data() + r * m);
    }
    simd::ComposeAxisRotations(sin_of.data(), cos_of.data(), axes.data(),
                               static_cast<int>(axes.size()), m, q.data(), q.data() + m,
                               q.data() + 2 * m, q.data() + 3 * m);
    out[i] = {q[0], q[m], q[2 * m], q[3 * m]};
  }
}

RotationBlocks::RotationBlocks(const Skeleton& skeleton, const MotionRows& rows,
                               const Parallelism& parallel)
    : RotationBlocks(skeleton, rows, nullptr, parallel, {}) {}

RotationBlocks::RotationBlocks(const Skeleton& skeleton, const Motion& motion,
                               const Parallelism& parallel)
    : own_rows_(std::in_place, motion), rows_(*own_rows_) {
  Init(skeleton, parallel, {});
}

RotationBlocks::RotationBlocks(const Skeleton& skeleton, const SmoothedMotion& smoothed,
                               const Parallelism& parallel, std::span<const int> joints)
    : RotationBlocks(skeleton, smoothed.input(), smoothed.smooths() ? &smoothed : nullptr, parallel,
                     joints) {}

RotationBlocks::RotationBlocks(const Skeleton& skeleton, const MotionRows& rows,
                               const SmoothedMotion* smoothed, const Parallelism& parallel,
                               std::span<const int> joints)
    : rows_(rows), smoothed_(smoothed) {
  Init(skeleton, parallel, joints);
}

void RotationBlocks::Init(const Skeleton& skeleton, const Parallelism& parallel,
                          std::span<const int> only) {
  frames_ = rows_.frames();
  channels_ = rows_.channels();
  const std::size_t joints = skeleton.joints.size();
  std::vector<char> rotated(joints, only.empty() ? 1 : 0);
  for (int j : only) {
    if (j >= 0 && static_cast<std::size_t>(j) < joints) rotated[static_cast<std::size_t>(j)] = 1;
  }
  first_channel_.reserve(joints + 1);
  for (std::size_t i = 0; i < joints; ++i) {
    const Joint& j = skeleton.joints[i];
    first_channel_.push_back(static_cast<int>(column_.size()));
    // A joint left out has no rotation channels here: the identity and zero steps.
    if (!rotated[i]) continue;
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
      if (!IsRotation(j.channels[k])) continue;
      column_.push_back(j.first_channel + static_cast<int>(k));
      axis_.push_back(AxisOf(j.channels[k]));
    }
  }
  first_channel_.push_back(static_cast<int>(column_.size()));
  constexpr std::size_t m = simd::kLaneMultiple;
  // The steps of the block's frames rounded up to m read one quaternion more.
  const std::size_t steps = (kFrames + m - 1) / m * m;
  stride_ = (steps + 1 + m - 1) / m * m;
  Allocate(own_);
  // Every cursor's scratch is sized here, so that no thread allocates later.
  if (smoothed_) own_cursor_ = smoothed_->Start(kFrames + 1);
  const int pieces = PieceCount(static_cast<std::size_t>(frames_),
                                static_cast<std::size_t>(std::max(1, parallel.min_chunk_frames)),
                                parallel.threads);
  if (pieces > 1) {
    const int helpers = pieces - 1;
    ring_.resize(static_cast<std::size_t>(2 * helpers + 1));
    for (auto& b : ring_) {
      b = std::make_unique<Block>();
      Allocate(*b);
    }
    ready_.assign(ring_.size(), -1);
    helper_cursors_.resize(static_cast<std::size_t>(helpers));
    if (smoothed_) {
      for (auto& c : helper_cursors_) c = smoothed_->Start(kFrames + 1);
    }
    for (auto& c : helper_cursors_) helpers_.emplace_back([this, &c] { Help(c); });
  }
}

RotationBlocks::~RotationBlocks() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
}

void RotationBlocks::Allocate(Block& b) const {
  const std::size_t joints = first_channel_.size() - 1;
  b.degrees.resize(column_.size() * stride_);
  b.sin.resize(b.degrees.size());
  b.cos.resize(b.degrees.size());
  for (std::size_t r = 0; r < column_.size(); ++r) {
    b.sin_of.push_back(b.sin.data() + r * stride_);
    b.cos_of.push_back(b.cos.data() + r * stride_);
  }
  // A joint without rotation channels keeps the identity and zero steps, written once here.
  b.quat.assign(joints * 4 * stride_, 0.0);
  b.step.assign(joints * 4 * stride_, 0.0);
  b.amount.assign(joints, Vec3{0, 0, 0});
  // The block's frames and the one before.
  b.rows.resize(static_cast<std::size_t>(kFrames + 1) * channels_);
  for (std::size_t j = 0; j < joints; ++j) {
    std::fill_n(b.quat.begin() + static_cast<std::ptrdiff_t>(Offset(static_cast<int>(j), 0)),
                stride_, 1.0);
  }
}

void RotationBlocks::ComputeInto(int block, Block& out, SmoothedMotion::Cursor& cursor) const {
  out.first = block * kFrames;
  out.count = std::min(kFrames, frames_ - out.first);
  out.rows_first = std::max(out.first - 1, 0);
  const int rows = out.first + out.count - out.rows_first;
  if (smoothed_) {
    smoothed_->Rows(out.rows_first, rows, cursor, out.rows.data());
    out.row_data = out.rows.data();
  } else {
    out.row_data = rows_.Read(out.rows_first, rows, out.rows);
  }
  const std::size_t channels = column_.size();
  // Lane 0 holds the frame before the block (frame 0 itself for the first block, so its step is
  // 0), lanes 1.. the block's frames; lanes past the block repeat its last frame, whose steps
  // are then exactly 0 and add nothing to the amounts.
  // Transposed a lane multiple of frames at a time, so that each write fills whole lanes.
  constexpr std::size_t m = simd::kLaneMultiple;
  std::array<const double*, m> row_of;
  for (std::size_t t0 = 0; t0 < stride_; t0 += m) {
    for (std::size_t i = 0; i < m; ++i) {
      const int t = static_cast<int>(t0 + i);
      const int f = t == 0 ? std::max(out.first - 1, 0)
                           : std::min(out.first + t - 1, out.first + out.count - 1);
      row_of[i] = RowOf(out, f);
    }
    for (std::size_t r = 0; r < channels; ++r) {
      double* lanes = out.degrees.data() + r * stride_ + t0;
      const int column = column_[r];
      for (std::size_t i = 0; i < m; ++i) lanes[i] = row_of[i][column];
    }
  }
  simd::HalfAngleSinCos(out.degrees.data(), out.degrees.size(), out.sin.data(), out.cos.data());
  const std::size_t steps = (static_cast<std::size_t>(out.count) + m - 1) / m * m;
  for (std::size_t j = 0; j + 1 < first_channel_.size(); ++j) {
    const int begin = first_channel_[j], count = first_channel_[j + 1] - begin;
    if (count == 0) continue;
    const int joint = static_cast<int>(j);
    double* q = out.quat.data() + Offset(joint, 0);
    simd::ComposeAxisRotations(out.sin_of.data() + begin, out.cos_of.data() + begin,
                               axis_.data() + begin, count, stride_, q, q + stride_,
                               q + 2 * stride_, q + 3 * stride_);
    double* st = out.step.data() + Offset(joint, 0);
    simd::RotationSteps(q, q + stride_, q + 2 * stride_, q + 3 * stride_, steps, st, st + stride_,
                        st + 2 * stride_, st + 3 * stride_, out.amount[j].data());
  }
}

void RotationBlocks::Compute(int block) {
  if (helpers_.empty() || block != reading_ + 1) {
    ComputeInto(block, own_, own_cursor_);
    cur_ = &own_;
    return;
  }
  const std::size_t slot = static_cast<std::size_t>(block) % ring_.size();
  std::unique_lock lock(mu_);
  reading_ = block;  // frees the slot of the block before for a helper
  cv_.notify_all();
  // While the block is not ready, the reader computes blocks no helper has taken yet (when the
  // helpers are the slower side, they would otherwise leave its thread idle).
  while (ready_[slot] != block) {
    if (!TakeNext(lock, own_cursor_)) cv_.wait(lock);
  }
  cur_ = ring_[slot].get();
}

bool RotationBlocks::TakeNext(std::unique_lock<std::mutex>& lock, SmoothedMotion::Cursor& cursor) {
  // Block b goes into the slot of block b - ring, which the reader has left once it asked for a
  // later block.
  const int ring = static_cast<int>(ring_.size());
  if (next_ >= block_count() || next_ >= reading_ + ring) return false;
  const int b = next_++;
  lock.unlock();
  ComputeInto(b, *ring_[static_cast<std::size_t>(b % ring)], cursor);
  lock.lock();
  ready_[static_cast<std::size_t>(b % ring)] = b;
  cv_.notify_all();
  return true;
}

void RotationBlocks::Help(SmoothedMotion::Cursor& cursor) {
  std::unique_lock lock(mu_);
  while (!stop_) {
    if (!TakeNext(lock, cursor)) cv_.wait(lock);
  }
}

void RotationBlocks::Rotations(int i, std::span<Quat> out) const {
  for (std::size_t j = 0; j < out.size(); ++j) out[j] = rotation(static_cast<int>(j), i);
}

Vec3 RotationVectorDegrees(const Quat& in) {
  Quat q = in;
  if (q.w < 0) q = {-q.w, -q.x, -q.y, -q.z};
  const double s = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
  if (s < 1e-300) return {0, 0, 0};
  // atan2 is accurate for both small and large angles, unlike acos(w).
  const double angle = 2.0 * std::atan2(s, q.w) * kRadToDeg;
  const double k = angle / s;
  return {q.x * k, q.y * k, q.z * k};
}

double WrapDegrees(double degrees) {
  // Already in range (the usual frame-to-frame step): fmod would return it unchanged.
  if (degrees > -180.0 && degrees <= 180.0) return degrees;
  double r = std::fmod(degrees, 360.0);  // (-360, 360)
  if (r <= -180.0) r += 360.0;
  if (r > 180.0) r -= 360.0;
  return r;
}

}  // namespace motiondb
