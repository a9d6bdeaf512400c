// The kernel of value_check_simd.h, written once with Highway and compiled per target (as
// rotation_simd.cc).
// Highway's headers go in this order, after HWY_TARGET_INCLUDE.
// clang-format off
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "engine/value_check_simd.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
// clang-format on

#include "engine/value_check_simd.h"

#include <cmath>

HWY_BEFORE_NAMESPACE();
namespace motiondb::simd {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

bool AllWithinImpl(const double* v, std::size_t n, double limit) {
  const hn::ScalableTag<double> d;
  const std::size_t lanes = hn::Lanes(d);
  const auto lim = hn::Set(d, limit);
  // A NaN compares false, so it fails the check like a value out of range.
  auto ok = hn::FirstN(d, lanes);
  std::size_t i = 0;
  for (; i + lanes <= n; i += lanes) ok = hn::And(ok, hn::Le(hn::Abs(hn::LoadU(d, v + i)), lim));
  bool all = hn::AllTrue(d, ok);
  for (; i < n; ++i) all &= std::fabs(v[i]) <= limit;
  return all;
}

}  // namespace HWY_NAMESPACE
}  // namespace motiondb::simd
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace motiondb::simd {

HWY_EXPORT(AllWithinImpl);

bool AllWithin(const double* v, std::size_t n, double limit) {
  return HWY_DYNAMIC_DISPATCH(AllWithinImpl)(v, n, limit);
}

}  // namespace motiondb::simd
#endif  // HWY_ONCE
