#include "engine/numeric_limits.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <vector>

#include "engine/value_check_simd.h"

namespace motiondb {

namespace {

// Shortest round-trip text of v ("1e+160", "-0.5", "nan").
std::string Num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

// The texts below spell the constants out; a change of a constant must change its text.
static_assert(kMaxAbsValue == 1e9 && kMinFrameTime == 1e-4 && kMaxFrameTime == 1e3);

std::string AcceptedValueRange() { return "|value| <= 1e9"; }

std::string AcceptedFrameTimeRange() { return "1e-4 .. 1e3 seconds"; }

Status ValidateClipNumbers(const Clip& clip, const std::string& what) {
  return ValidateClipNumbers(clip, InMemoryRows(clip.motion), what);
}

Status ValidateClipNumbers(const Clip& clip, const MotionRows& rows, const std::string& what) {
  const Skeleton& sk = clip.skeleton;
  const Motion& m = clip.motion;
  if (!IsAcceptedFrameTime(m.frame_time)) {
    return InvalidArgument(what + ": frame time " + Num(m.frame_time) + " is outside " +
                           AcceptedFrameTimeRange());
  }
  static constexpr const char* kAxis[3] = {"x", "y", "z"};
  for (const Joint& j : sk.joints) {
    for (int k = 0; k < 3; ++k) {
      if (!IsAcceptedValue(j.offset[k])) {
        return InvalidArgument(what + ": joint '" + j.name + "' OFFSET " + kAxis[k] + " " +
                               Num(j.offset[k]) + " is outside " + AcceptedValueRange());
      }
    }
    for (std::size_t e = 0; e < j.end_sites.size(); ++e) {
      for (int k = 0; k < 3; ++k) {
        if (!IsAcceptedValue(j.end_sites[e][k])) {
          return InvalidArgument(what + ": End Site " + std::to_string(e + 1) + " of joint '" +
                                 j.name + "' OFFSET " + kAxis[k] + " " + Num(j.end_sites[e][k]) +
                                 " is outside " + AcceptedValueRange());
        }
      }
    }
  }
  // A block of rows at a time, one branch-light pass; the offender is located only on failure.
  constexpr int kStep = 4096;
  const int channels = rows.channels() > 0 ? rows.channels() : 1;
  std::vector<double> scratch;
  for (int begin = 0; begin < rows.frames(); begin += kStep) {
    const int count = std::min(kStep, rows.frames() - begin);
    const std::size_t n = static_cast<std::size_t>(count) * static_cast<std::size_t>(channels);
    const double* v = rows.Read(begin, count, scratch);
    if (simd::AllWithin(v, n, kMaxAbsValue)) continue;
    for (std::size_t i = 0; i < n; ++i) {
      if (IsAcceptedValue(v[i])) continue;
      const int frame = begin + static_cast<int>(i / static_cast<std::size_t>(channels));
      const int column = static_cast<int>(i % static_cast<std::size_t>(channels));
      std::string where = "channel " + std::to_string(column);
      for (const Joint& j : sk.joints) {
        const int k = column - j.first_channel;
        if (k >= 0 && k < static_cast<int>(j.channels.size())) {
          where = "joint '" + j.name + "' channel " + ChannelName(j.channels[k]);
          break;
        }
      }
      return InvalidArgument(what + ": " + where + " frame " + std::to_string(frame) + ": " +
                             Num(v[i]) + " is outside " + AcceptedValueRange());
    }
  }
  return Status::Ok();
}

}  // namespace motiondb
