// The kernel of smoothing_simd.h, written once with Highway and compiled per target (as
// rotation_simd.cc).
// Highway's headers go in this order, after HWY_TARGET_INCLUDE.
// clang-format off
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "engine/smoothing_simd.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
// clang-format on

#include "engine/smoothing_simd.h"

HWY_BEFORE_NAMESPACE();
namespace motiondb::simd {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void WindowMeanImpl(const double* rows, std::size_t channels, int taps, double* out) {
  const hn::ScalableTag<double> d;
  const std::size_t lanes = hn::Lanes(d);
  const double n = taps;
  const auto vn = hn::Set(d, n);
  std::size_t k = 0;
  for (; k + lanes <= channels; k += lanes) {
    auto sum = hn::LoadU(d, rows + k);
    for (int i = 1; i < taps; ++i) {
      sum = hn::Add(sum, hn::LoadU(d, rows + static_cast<std::size_t>(i) * channels + k));
    }
    hn::StoreU(hn::Div(sum, vn), d, out + k);
  }
  for (; k < channels; ++k) {  // the channels past the last whole vector, one at a time
    double sum = rows[k];
    for (int i = 1; i < taps; ++i) sum += rows[static_cast<std::size_t>(i) * channels + k];
    out[k] = sum / n;
  }
}

std::size_t AddTurnsUntilWrapImpl(const double* rows, std::size_t n, std::size_t channels,
                                  const double* rotation, const double* turns, std::size_t from,
                                  double* out) {
  const hn::ScalableTag<double> d;
  const std::size_t lanes = hn::Lanes(d);
  const auto low = hn::Set(d, -180.0), high = hn::Set(d, 180.0), zero = hn::Zero(d);
  for (std::size_t r = from; r < n; ++r) {
    const double* row = rows + r * channels;
    if (r > 0) {
      const double* before = row - channels;
      auto wraps = hn::Lt(zero, zero);  // all false
      std::size_t k = 0;
      for (; k + lanes <= channels; k += lanes) {
        const auto step = hn::Sub(hn::LoadU(d, row + k), hn::LoadU(d, before + k));
        const auto out_of_range = hn::Or(hn::Le(step, low), hn::Gt(step, high));
        wraps = hn::Or(wraps, hn::And(hn::Ne(hn::LoadU(d, rotation + k), zero), out_of_range));
      }
      bool any = !hn::AllFalse(d, wraps);
      for (; k < channels; ++k) {
        const double step = row[k] - before[k];
        any |= rotation[k] != 0 && (step <= -180.0 || step > 180.0);
      }
      if (any) return r;
    }
    double* dst = out + r * channels;
    std::size_t k = 0;
    for (; k + lanes <= channels; k += lanes) {
      hn::StoreU(hn::Add(hn::LoadU(d, row + k), hn::LoadU(d, turns + k)), d, dst + k);
    }
    for (; k < channels; ++k) dst[k] = row[k] + turns[k];
  }
  return n;
}

}  // namespace HWY_NAMESPACE
}  // namespace motiondb::simd
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace motiondb::simd {

HWY_EXPORT(WindowMeanImpl);
HWY_EXPORT(AddTurnsUntilWrapImpl);

void WindowMean(const double* rows, std::size_t channels, int taps, double* out) {
  HWY_DYNAMIC_DISPATCH(WindowMeanImpl)(rows, channels, taps, out);
}

std::size_t AddTurnsUntilWrap(const double* rows, std::size_t n, std::size_t channels,
                              const double* rotation, const double* turns, std::size_t from,
                              double* out) {
  return HWY_DYNAMIC_DISPATCH(AddTurnsUntilWrapImpl)(rows, n, channels, rotation, turns, from, out);
}

}  // namespace motiondb::simd
#endif  // HWY_ONCE
