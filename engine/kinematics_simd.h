// Forward kinematics in SIMD lanes over frames (PoseBlocks, pose_blocks.h), compiled by Highway
// for every x86 instruction set it targets and dispatched at run time, like rotation_simd.h.
// Internal to the engine.
//
// Exact: each lane does the multiplies, adds and subtracts of Multiply and Rotate (rotation.cc)
// in their order, and this file is compiled without contraction into fused multiply-adds, so a
// lane's numbers are those of the scalar PlaceJoint (kinematics.cc), bit for bit, on every
// target.
#pragma once

#include <cstddef>

namespace motiondb::simd {

// A child joint placed from its parent, for lanes i in [0, n) (n a multiple of kLaneMultiple,
// rotation_simd.h): q = parent_q * local_q (Multiply) and p = parent_p + Rotate(parent_q,
// local_p). Quaternions are 4 arrays (w, x, y, z), positions 3 (x, y, z).
void PlaceChildJoint(const double* const* parent_q, const double* const* parent_p,
                     const double* const* local_q, const double* const* local_p, std::size_t n,
                     double* const* q, double* const* p);

}  // namespace motiondb::simd
