// The moving average of SmoothedMotion (smoothed_motion.h) in SIMD lanes over a row's channels,
// compiled by Highway for every x86 instruction set it targets and dispatched at run time, like
// rotation_simd.h. Internal to the engine.
//
// Exact: each lane adds the rows in row order and then divides once, the IEEE operations of the
// scalar loop (no multiply, so nothing can be fused), so the bits are the same on every target.
#pragma once

#include <cstddef>

namespace motiondb::simd {

// out[k] = (rows[k] + rows[channels + k] + ... + rows[(taps - 1) * channels + k]) / taps for k
// in [0, channels): the mean of `taps` consecutive rows of `channels` values.
void WindowMean(const double* rows, std::size_t channels, int taps, double* out);

}  // namespace motiondb::simd
