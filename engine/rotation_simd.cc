// The kernels of rotation_simd.h, written once with Highway and compiled per target: this file
// includes itself through hwy/foreach_target.h once for every instruction set, and HWY_EXPORT /
// HWY_DYNAMIC_DISPATCH pick the best one at run time.
// Highway's headers go in this order, after HWY_TARGET_INCLUDE.
// clang-format off
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "engine/rotation_simd.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>
// clang-format on

#include "engine/rotation_simd.h"

HWY_BEFORE_NAMESPACE();
namespace motiondb::simd {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void HalfAngleSinCosImpl(const double* degrees, std::size_t n, double* out_sin, double* out_cos) {
  const hn::CappedTag<double, kLaneMultiple> d;
  const auto turn = hn::Set(d, 720.0);
  const auto per_turn = hn::Set(d, 1.0 / 720.0);
  const auto to_half_radians = hn::Set(d, 3.14159265358979323846 / 360.0);
  for (std::size_t i = 0; i < n; i += hn::Lanes(d)) {
    const auto v = hn::LoadU(d, degrees + i);
    // v - 720 k is exact (k * 720 is an integer below 2^53 and the difference is smaller than
    // both), so the half angle is in [-pi, pi] however large v is.
    const auto reduced = hn::NegMulAdd(turn, hn::Round(hn::Mul(v, per_turn)), v);
    const auto half = hn::Mul(reduced, to_half_radians);
    hn::StoreU(hn::Sin(d, half), d, out_sin + i);
    hn::StoreU(hn::Cos(d, half), d, out_cos + i);
  }
}

void ComposeAxisRotationsImpl(const double* const* sin, const double* const* cos, const int* axes,
                              int count, std::size_t n, double* w_out, double* x_out, double* y_out,
                              double* z_out) {
  const hn::CappedTag<double, kLaneMultiple> d;
  const auto zero = hn::Zero(d);
  for (std::size_t i = 0; i < n; i += hn::Lanes(d)) {
    // The first factor from the identity: (cos, sin on its axis).
    const auto c0 = hn::LoadU(d, cos[0] + i);
    const auto s0 = hn::LoadU(d, sin[0] + i);
    auto w = c0;
    auto x = axes[0] == 0 ? s0 : zero;
    auto y = axes[0] == 1 ? s0 : zero;
    auto z = axes[0] == 2 ? s0 : zero;
    for (int k = 1; k < count; ++k) {
      // q * (c, s e_axis), Multiply of rotation.cc with the zero terms left out.
      const auto c = hn::LoadU(d, cos[k] + i);
      const auto s = hn::LoadU(d, sin[k] + i);
      decltype(w) nw, nx, ny, nz;
      if (axes[k] == 0) {
        nw = hn::Sub(hn::Mul(w, c), hn::Mul(x, s));
        nx = hn::Add(hn::Mul(w, s), hn::Mul(x, c));
        ny = hn::Add(hn::Mul(y, c), hn::Mul(z, s));
        nz = hn::Sub(hn::Mul(z, c), hn::Mul(y, s));
      } else if (axes[k] == 1) {
        nw = hn::Sub(hn::Mul(w, c), hn::Mul(y, s));
        nx = hn::Sub(hn::Mul(x, c), hn::Mul(z, s));
        ny = hn::Add(hn::Mul(w, s), hn::Mul(y, c));
        nz = hn::Add(hn::Mul(z, c), hn::Mul(x, s));
      } else {
        nw = hn::Sub(hn::Mul(w, c), hn::Mul(z, s));
        nx = hn::Add(hn::Mul(x, c), hn::Mul(y, s));
        ny = hn::Sub(hn::Mul(y, c), hn::Mul(x, s));
        nz = hn::Add(hn::Mul(w, s), hn::Mul(z, c));
      }
      w = nw;
      x = nx;
      y = ny;
      z = nz;
    }
    hn::StoreU(w, d, w_out + i);
    hn::StoreU(x, d, x_out + i);
    hn::StoreU(y, d, y_out + i);
    hn::StoreU(z, d, z_out + i);
  }
}

void RotationStepsImpl(const double* w, const double* x, const double* y, const double* z,
                       std::size_t n, double* sx, double* sy, double* sz, double* angle,
                       double* amount) {
  const hn::CappedTag<double, kLaneMultiple> d;
  const auto tiny = hn::Set(d, 1e-300);
  const auto half_pi = hn::Set(d, 3.14159265358979323846 / 2);
  const auto to_degrees = hn::Set(d, 360.0 / 3.14159265358979323846);  // 2 * 180 / pi
  auto ax = hn::Zero(d), ay = hn::Zero(d), az = hn::Zero(d);
  for (std::size_t k = 0; k < n; k += hn::Lanes(d)) {
    const auto aw = hn::LoadU(d, w + k), a_x = hn::LoadU(d, x + k), a_y = hn::LoadU(d, y + k),
               a_z = hn::LoadU(d, z + k);
    const auto bw = hn::LoadU(d, w + k + 1), bx = hn::LoadU(d, x + k + 1),
               by = hn::LoadU(d, y + k + 1), bz = hn::LoadU(d, z + k + 1);
    const auto same = hn::And(hn::And(hn::Eq(aw, bw), hn::Eq(a_x, bx)),
                              hn::And(hn::Eq(a_y, by), hn::Eq(a_z, bz)));
    // conj(a) * b
    auto rw = hn::Add(hn::Add(hn::Mul(aw, bw), hn::Mul(a_x, bx)),
                      hn::Add(hn::Mul(a_y, by), hn::Mul(a_z, bz)));
    auto rx = hn::Add(hn::Sub(hn::Mul(aw, bx), hn::Mul(a_x, bw)),
                      hn::Sub(hn::Mul(a_z, by), hn::Mul(a_y, bz)));
    auto ry = hn::Add(hn::Sub(hn::Mul(aw, by), hn::Mul(a_y, bw)),
                      hn::Sub(hn::Mul(a_x, bz), hn::Mul(a_z, bx)));
    auto rz = hn::Add(hn::Sub(hn::Mul(aw, bz), hn::Mul(a_z, bw)),
                      hn::Sub(hn::Mul(a_y, bx), hn::Mul(a_x, by)));
    // The shortest arc: w >= 0.
    const auto flip = hn::Lt(rw, hn::Zero(d));
    rw = hn::Abs(rw);
    rx = hn::IfThenElse(flip, hn::Neg(rx), rx);
    ry = hn::IfThenElse(flip, hn::Neg(ry), ry);
    rz = hn::IfThenElse(flip, hn::Neg(rz), rz);
    const auto s = hn::Sqrt(hn::MulAdd(rx, rx, hn::MulAdd(ry, ry, hn::Mul(rz, rz))));
    // atan2(s, w) for s, w >= 0 from atan of a ratio in [0, 1].
    const auto ratio = hn::Div(hn::Min(s, rw), hn::Max(hn::Max(s, rw), tiny));
    const auto a = hn::Atan(d, ratio);
    const auto half = hn::IfThenElse(hn::Gt(s, rw), hn::Sub(half_pi, a), a);
    const auto zero = hn::Or(same, hn::Lt(s, tiny));
    const auto deg = hn::IfThenZeroElse(zero, hn::Mul(half, to_degrees));
    const auto per = hn::Div(deg, hn::Max(s, tiny));
    const auto vx = hn::Mul(rx, per), vy = hn::Mul(ry, per), vz = hn::Mul(rz, per);
    hn::StoreU(vx, d, sx + k);
    hn::StoreU(vy, d, sy + k);
    hn::StoreU(vz, d, sz + k);
    hn::StoreU(deg, d, angle + k);
    ax = hn::Add(ax, hn::Abs(vx));
    ay = hn::Add(ay, hn::Abs(vy));
    az = hn::Add(az, hn::Abs(vz));
  }
  // The lanes summed in lane order.
  HWY_ALIGN double lanes[3][hn::MaxLanes(d)];
  hn::Store(ax, d, lanes[0]);
  hn::Store(ay, d, lanes[1]);
  hn::Store(az, d, lanes[2]);
  for (int a = 0; a < 3; ++a) {
    double sum = 0;
    for (std::size_t l = 0; l < hn::Lanes(d); ++l) sum += lanes[a][l];
    amount[a] = sum;
  }
}

const char* TargetName() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace motiondb::simd
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace motiondb::simd {

HWY_EXPORT(HalfAngleSinCosImpl);
HWY_EXPORT(ComposeAxisRotationsImpl);
HWY_EXPORT(RotationStepsImpl);
HWY_EXPORT(TargetName);

void HalfAngleSinCos(const double* degrees, std::size_t n, double* out_sin, double* out_cos) {
  HWY_DYNAMIC_DISPATCH(HalfAngleSinCosImpl)(degrees, n, out_sin, out_cos);
}

void ComposeAxisRotations(const double* const* sin, const double* const* cos, const int* axes,
                          int count, std::size_t n, double* w, double* x, double* y, double* z) {
  HWY_DYNAMIC_DISPATCH(ComposeAxisRotationsImpl)(sin, cos, axes, count, n, w, x, y, z);
}

void RotationSteps(const double* w, const double* x, const double* y, const double* z,
                   std::size_t n, double* sx, double* sy, double* sz, double* angle,
                   double* amount) {
  HWY_DYNAMIC_DISPATCH(RotationStepsImpl)(w, x, y, z, n, sx, sy, sz, angle, amount);
}

const char* DispatchedTarget() { return HWY_DYNAMIC_DISPATCH(TargetName)(); }

}  // namespace motiondb::simd
#endif  // HWY_ONCE
