// The moving average of SmoothedMotion (smoothed_motion.h) in SIMD lanes over a row's channels,
// compiled by Highway for every x86 instruction set it targets and dispatched at run time, like
// rotation_simd.h. Internal to the engine.
//
// Exact: each lane adds the rows in row order and then divides once, the IEEE operations of the
// scalar loop (no multiply, so nothing can be fused), so the bits are the same on every target.
// The unwrapping adds a whole number of turns to each value, one add, as the scalar loop does.
#pragma once

#include <cstddef>

namespace motiondb::simd {

// out[k] = (rows[k] + rows[channels + k] + ... + rows[(taps - 1) * channels + k]) / taps for k
// in [0, channels): the mean of `taps` consecutive rows of `channels` values.
void WindowMean(const double* rows, std::size_t channels, int taps, double* out);

// The unwrapping of rotation channels before the mean, a row at a time from row `from` of `n`
// rows of `channels` values: out's row r = rows' row r + turns, for as long as no rotation
// channel (rotation[k] != 0) of row r (r >= 1) steps from row r - 1 by 180 degrees or more
// (step <= -180 or step > 180). Returns the first row that does, unwritten (its turns change
// first), or n.
std::size_t AddTurnsUntilWrap(const double* rows, std::size_t n, std::size_t channels,
                              const double* rotation, const double* turns, std::size_t from,
                              double* out);

}  // namespace motiondb::simd
