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

}  // namespace HWY_NAMESPACE
}  // namespace motiondb::simd
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace motiondb::simd {

HWY_EXPORT(WindowMeanImpl);

void WindowMean(const double* rows, std::size_t channels, int taps, double* out) {
  HWY_DYNAMIC_DISPATCH(WindowMeanImpl)(rows, channels, taps, out);
}

}  // namespace motiondb::simd
#endif  // HWY_ONCE
