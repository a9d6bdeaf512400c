// The range check of ValidateClipNumbers (numeric_limits.h) in SIMD lanes over a block of motion
// values, compiled by Highway for every x86 instruction set it targets and dispatched at run
// time, like rotation_simd.h. Internal to the engine.
#pragma once

#include <cstddef>

namespace motiondb::simd {

// True when every v[i], i in [0, n), has |v[i]| <= limit (false for a NaN).
bool AllWithin(const double* v, std::size_t n, double limit);

}  // namespace motiondb::simd
