// SIMD kernels of the batch rotation math (RotationBlocks, rotation.h): plain arrays in and out,
// lanes over frames. Compiled by Highway for every x86 instruction set it targets and dispatched
// at run time to the widest one the CPU has. Internal to the engine.
//
// Accuracy: sin, cos and atan are Highway's (hwy/contrib/math, stated maximum error 3 ULP); the
// products and sums round as the scalar formulas of rotation.cc do, except that targets with FMA
// fuse multiply-adds. Results therefore agree with JointRotation / RotationVectorDegrees within
// a few ULP, and are the same on every machine that dispatches to the same target.
#pragma once

#include <cstddef>

namespace motiondb::simd {

// Every array length given to the kernels is a multiple of this; the kernels use at most this
// many lanes (the 8 doubles of AVX-512, the widest x86 target).
inline constexpr std::size_t kLaneMultiple = 8;

// out_sin[i], out_cos[i] = sin and cos of half of degrees[i], in radians. The angle is first
// reduced by whole turns of the half angle (720 degrees), which is exact, so any |degrees| up to
// the rule of numeric_limits.h (1e9) is accurate.
void HalfAngleSinCos(const double* degrees, std::size_t n, double* out_sin, double* out_cos);

// q = R_0 * R_1 * ... * R_(count-1), R_k the rotation about axes[k] (0 x, 1 y, 2 z) whose half
// angle has sines sin[k][i] and cosines cos[k][i]; 1 <= count <= 3. Writes w, x, y, z [0, n).
void ComposeAxisRotations(const double* const* sin, const double* const* cos, const int* axes,
                          int count, std::size_t n, double* w, double* x, double* y, double* z);

// Steps between consecutive quaternions: for k in [0, n), r = conj(q[k]) * q[k + 1] (q read from
// [0, n], so the arrays hold n + 1 values), as the rotation vector of its shortest arc in degrees
// (sx, sy, sz) and its angle (RotationVectorDegrees). A step whose two quaternions are equal is
// exactly 0. amount[0..2] = the sums over k of |sx|, |sy|, |sz|, in an order fixed per target.
void RotationSteps(const double* w, const double* x, const double* y, const double* z,
                   std::size_t n, double* sx, double* sy, double* sz, double* angle,
                   double* amount);

// The name of the instruction set the kernels dispatch to on this machine ("AVX3", "AVX2",
// "SSE4", ...), for benchmarks and reports.
const char* DispatchedTarget();

}  // namespace motiondb::simd
