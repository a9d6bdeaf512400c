// The kernel of kinematics_simd.h, written once with Highway and compiled per target (as
// rotation_simd.cc). engine/CMakeLists.txt compiles this file with -ffp-contract=off: a fused
// multiply-add would round differently from the scalar code.
// Highway's headers go in this order, after HWY_TARGET_INCLUDE.
// clang-format off
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "engine/kinematics_simd.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
// clang-format on

#include "engine/kinematics_simd.h"

#include "engine/rotation_simd.h"

HWY_BEFORE_NAMESPACE();
namespace motiondb::simd {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void PlaceChildJointImpl(const double* const* parent_q, const double* const* parent_p,
                         const double* const* local_q, const double* const* local_p, std::size_t n,
                         double* const* q, double* const* p) {
  const hn::CappedTag<double, kLaneMultiple> d;
  const auto two = hn::Set(d, 2.0);
  for (std::size_t i = 0; i < n; i += hn::Lanes(d)) {
    const auto aw = hn::LoadU(d, parent_q[0] + i), ax = hn::LoadU(d, parent_q[1] + i),
               ay = hn::LoadU(d, parent_q[2] + i), az = hn::LoadU(d, parent_q[3] + i);
    const auto bw = hn::LoadU(d, local_q[0] + i), bx = hn::LoadU(d, local_q[1] + i),
               by = hn::LoadU(d, local_q[2] + i), bz = hn::LoadU(d, local_q[3] + i);
    // Multiply(a, b), each sum from left to right as rotation.cc writes it.
    hn::StoreU(hn::Sub(hn::Sub(hn::Sub(hn::Mul(aw, bw), hn::Mul(ax, bx)), hn::Mul(ay, by)),
                       hn::Mul(az, bz)),
               d, q[0] + i);
    hn::StoreU(hn::Sub(hn::Add(hn::Add(hn::Mul(aw, bx), hn::Mul(ax, bw)), hn::Mul(ay, bz)),
                       hn::Mul(az, by)),
               d, q[1] + i);
    hn::StoreU(hn::Add(hn::Add(hn::Sub(hn::Mul(aw, by), hn::Mul(ax, bz)), hn::Mul(ay, bw)),
                       hn::Mul(az, bx)),
               d, q[2] + i);
    hn::StoreU(hn::Add(hn::Sub(hn::Add(hn::Mul(aw, bz), hn::Mul(ax, by)), hn::Mul(ay, bx)),
                       hn::Mul(az, bw)),
               d, q[3] + i);
    // Rotate(a, v): v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z).
    const auto vx = hn::LoadU(d, local_p[0] + i), vy = hn::LoadU(d, local_p[1] + i),
               vz = hn::LoadU(d, local_p[2] + i);
    const auto cx = hn::Sub(hn::Mul(ay, vz), hn::Mul(az, vy));
    const auto cy = hn::Sub(hn::Mul(az, vx), hn::Mul(ax, vz));
    const auto cz = hn::Sub(hn::Mul(ax, vy), hn::Mul(ay, vx));
    const auto ccx = hn::Sub(hn::Mul(ay, cz), hn::Mul(az, cy));
    const auto ccy = hn::Sub(hn::Mul(az, cx), hn::Mul(ax, cz));
    const auto ccz = hn::Sub(hn::Mul(ax, cy), hn::Mul(ay, cx));
    const auto dx = hn::Add(vx, hn::Mul(two, hn::Add(hn::Mul(aw, cx), ccx)));
    const auto dy = hn::Add(vy, hn::Mul(two, hn::Add(hn::Mul(aw, cy), ccy)));
    const auto dz = hn::Add(vz, hn::Mul(two, hn::Add(hn::Mul(aw, cz), ccz)));
    hn::StoreU(hn::Add(hn::LoadU(d, parent_p[0] + i), dx), d, p[0] + i);
    hn::StoreU(hn::Add(hn::LoadU(d, parent_p[1] + i), dy), d, p[1] + i);
    hn::StoreU(hn::Add(hn::LoadU(d, parent_p[2] + i), dz), d, p[2] + i);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace motiondb::simd
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace motiondb::simd {

HWY_EXPORT(PlaceChildJointImpl);

void PlaceChildJoint(const double* const* parent_q, const double* const* parent_p,
                     const double* const* local_q, const double* const* local_p, std::size_t n,
                     double* const* q, double* const* p) {
  HWY_DYNAMIC_DISPATCH(PlaceChildJointImpl)(parent_q, parent_p, local_q, local_p, n, q, p);
}

}  // namespace motiondb::simd
#endif  // HWY_ONCE
