#include "engine/energy.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "engine/parallel.h"
#include "engine/rotation.h"

namespace motiondb {

const char* EnergyModeName(EnergyMode m) {
  switch (m) {
    case EnergyMode::kRotvec:
      return "rotvec";
    case EnergyMode::kEuler:
      return "euler";
    case EnergyMode::kPaper:
      return "paper";
  }
  return "?";
}

const char* NormalizationName(EnergyNormalization n) {
  switch (n) {
    case EnergyNormalization::kPerSecond:
      return "per-second";
    case EnergyNormalization::kNone:
      return "none";
  }
  return "?";
}

Result<EnergyMode> ParseEnergyMode(std::string_view s) {
  if (s == "rotvec") return EnergyMode::kRotvec;
  if (s == "euler") return EnergyMode::kEuler;
  if (s == "paper") return EnergyMode::kPaper;
  return InvalidArgument("unknown energy mode '" + std::string(s) +
                         "' (expected rotvec, euler or paper)");
}

Result<EnergyNormalization> ParseNormalization(std::string_view s) {
  if (s == "per-second") return EnergyNormalization::kPerSecond;
  if (s == "none") return EnergyNormalization::kNone;
  return InvalidArgument("unknown normalisation '" + std::string(s) +
                         "' (expected per-second or none)");
}

namespace {

constexpr double kDefaultRange = 180.0;

struct Token {
  std::string_view text;
  int column = 0;  // 1-based
};

// Splits one line into whitespace-separated tokens, stopping at '#'.
std::vector<Token> Tokenize(std::string_view line) {
  std::vector<Token> out;
  std::size_t i = 0;
  while (i < line.size()) {
    const char c = line[i];
    if (c == '#') break;
    if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
      ++i;
      continue;
    }
    const std::size_t start = i;
    while (i < line.size() && line[i] != '#' && line[i] != ' ' && line[i] != '\t' &&
           line[i] != '\r' && line[i] != '\f' && line[i] != '\v') {
      ++i;
    }
    out.push_back({line.substr(start, i - start), static_cast<int>(start) + 1});
  }
  return out;
}

Status ErrorAt(int line, int column, std::string message) {
  return Status(StatusCode::kInvalidArgument, SourceLocation{line, column}, std::move(message));
}

}  // namespace

Result<RangeOfMotion> RangeOfMotion::Parse(std::string_view text) {
  RangeOfMotion rom;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
    const std::string_view line = text.substr(pos, end - pos);
    ++line_no;
    const std::vector<Token> tokens = Tokenize(line);
    if (!tokens.empty()) {
      if (tokens.size() < 3) {
        const int col = tokens.back().column + static_cast<int>(tokens.back().text.size());
        return ErrorAt(line_no, col,
                       tokens.size() == 1 ? "expected an axis (x, y, z or *) after the joint name"
                                          : "expected DEGREES after the axis");
      }
      if (tokens.size() > 3) {
        return ErrorAt(
            line_no, tokens[3].column,
            "expected end of line after DEGREES, found '" + std::string(tokens[3].text) + "'");
      }
      const std::string_view axis = tokens[1].text;
      int axis_index = -2;
      if (axis == "x" || axis == "X") axis_index = 0;
      if (axis == "y" || axis == "Y") axis_index = 1;
      if (axis == "z" || axis == "Z") axis_index = 2;
      if (axis == "*") axis_index = -1;
      if (axis_index == -2) {
        return ErrorAt(line_no, tokens[1].column,
                       "expected an axis x, y, z or *, found '" + std::string(axis) + "'");
      }
      const std::string_view num = tokens[2].text;
      double degrees = 0;
      const auto [ptr, ec] = std::from_chars(num.data(), num.data() + num.size(), degrees);
      if (ec != std::errc() || ptr != num.data() + num.size()) {
        return ErrorAt(line_no, tokens[2].column,
                       "expected a number of degrees, found '" + std::string(num) + "'");
      }
      if (!std::isfinite(degrees) || degrees <= 0) {
        return ErrorAt(line_no, tokens[2].column,
                       "range of motion must be finite and > 0, found '" + std::string(num) + "'");
      }
      const std::string joint(tokens[0].text);
      if (axis_index < 0) {
        for (int k = 0; k < 3; ++k) rom.Set(joint, k, degrees);
      } else {
        rom.Set(joint, axis_index, degrees);
      }
    }
    if (nl == std::string_view::npos) break;
    pos = nl + 1;
  }
  return rom;
}

Result<RangeOfMotion> RangeOfMotion::ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound("cannot open range-of-motion file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return InvalidArgument("cannot read range-of-motion file '" + path + "'");
  return Parse(ss.str());
}

void RangeOfMotion::Set(const std::string& joint, int axis, double degrees) {
  auto it = table_.find(joint);
  if (it == table_.end()) {
    it = table_.emplace(joint, Vec3{kDefaultRange, kDefaultRange, kDefaultRange}).first;
  }
  it->second[axis] = degrees;
}

double RangeOfMotion::Get(std::string_view joint, int axis) const {
  const auto it = table_.find(joint);
  return it == table_.end() ? kDefaultRange : it->second[axis];
}

namespace {

bool HasRotation(const Joint& j) {
  for (ChannelType c : j.channels) {
    if (IsRotation(c)) return true;
  }
  return false;
}

// V_j^k of every joint in the rotvec mode: the steps' |rotation vector| components summed
// (RotationBlocks), block by block in frame order. With threads, ranges of blocks are computed
// at once and their sums kept per block, then added in the same order.
std::vector<Vec3> RotvecAmounts(const Clip& clip, const MotionRows& rows,
                                const Parallelism& parallel) {
  const std::size_t n = clip.skeleton.joints.size();
  std::vector<Vec3> v(n, Vec3{0, 0, 0});
  if (clip.motion.frames < 2) return v;
  const int blocks = (clip.motion.frames + RotationBlocks::kFrames - 1) / RotationBlocks::kFrames;
  const int pieces = PieceCount(static_cast<std::size_t>(clip.motion.frames),
                                static_cast<std::size_t>(std::max(1, parallel.min_chunk_frames)),
                                parallel.threads);
  std::vector<Vec3> sums(pieces > 1 ? static_cast<std::size_t>(blocks) * n : 0);
  ParallelFor(pieces, [&](int k) {
    RotationBlocks rotations(clip.skeleton, rows);
    for (int b = blocks * k / pieces; b < blocks * (k + 1) / pieces; ++b) {
      rotations.Compute(b);
      for (std::size_t j = 0; j < n; ++j) {
        const Vec3& a = rotations.step_amount(static_cast<int>(j));
        if (pieces == 1) {
          for (int c = 0; c < 3; ++c) v[j][c] += a[c];
        } else {
          sums[static_cast<std::size_t>(b) * n + j] = a;
        }
      }
    }
  });
  if (pieces > 1) {
    for (int b = 0; b < blocks; ++b) {
      for (std::size_t j = 0; j < n; ++j) {
        for (int c = 0; c < 3; ++c) v[j][c] += sums[static_cast<std::size_t>(b) * n + j][c];
      }
    }
  }
  return v;
}

}  // namespace

ChannelAmounts::ChannelAmounts(const Skeleton& skeleton, EnergyMode mode, int frames)
    : skeleton_(skeleton), mode_(mode), frames_(frames) {
  for (const Joint& j : skeleton.joints) {
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      if (IsRotation(j.channels[c])) columns_.push_back(j.first_channel + static_cast<int>(c));
    }
  }
  sums_.assign(columns_.size(), 0.0);
}

void ChannelAmounts::Add(int f, std::span<const double> row, std::span<const double> previous) {
  if (f == 0) {
    first_.assign(row.begin(), row.end());
  } else if (mode_ == EnergyMode::kEuler) {
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      sums_[i] += std::abs(WrapDegrees(row[columns_[i]] - previous[columns_[i]]));
    }
  }
  if (mode_ == EnergyMode::kPaper && f == frames_ - 1) last_.assign(row.begin(), row.end());
}

std::vector<Vec3> ChannelAmounts::Amounts() const {
  std::vector<Vec3> v(skeleton_.joints.size(), Vec3{0, 0, 0});
  if (frames_ < 2) return v;
  std::size_t i = 0;
  for (std::size_t jn = 0; jn < skeleton_.joints.size(); ++jn) {
    const Joint& j = skeleton_.joints[jn];
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      if (!IsRotation(j.channels[c])) continue;
      const int axis = AxisOf(j.channels[c]);
      if (mode_ == EnergyMode::kEuler) {
        v[jn][axis] += sums_[i];
      } else {
        // The printed formula telescopes to the net displacement.
        v[jn][axis] += std::abs(last_[columns_[i]] - first_[columns_[i]]);
      }
      ++i;
    }
  }
  return v;
}

std::vector<JointEnergy> ComputeJointEnergies(const Clip& clip, const EnergyOptions& options,
                                              const Parallelism& parallel) {
  return ComputeJointEnergies(clip, InMemoryRows(clip.motion), options, parallel);
}

std::vector<JointEnergy> ComputeJointEnergies(const Clip& clip, const MotionRows& rows,
                                              const EnergyOptions& options,
                                              const Parallelism& parallel) {
  if (options.mode == EnergyMode::kRotvec) {
    return EnergiesFromAmounts(clip, options, RotvecAmounts(clip, rows, parallel));
  }
  const int frames = rows.frames();
  const auto channels = static_cast<std::size_t>(rows.channels());
  ChannelAmounts amounts(clip.skeleton, options.mode, frames);
  // kStep rows at a time, with the one before each stretch.
  constexpr int kStep = 256;
  std::vector<double> scratch;
  for (int begin = 0; begin < frames; begin += kStep) {
    const int from = std::max(begin - 1, 0);
    const int end = std::min(frames, begin + kStep);
    const double* block = rows.Read(from, end - from, scratch);
    for (int f = begin; f < end; ++f) {
      const std::span<const double> row(block + (f - from) * channels, channels);
      amounts.Add(f, row,
                  f > 0 ? std::span<const double>(row.data() - channels, channels)
                        : std::span<const double>());
    }
  }
  return EnergiesFromAmounts(clip, options, amounts.Amounts());
}

std::vector<JointEnergy> EnergiesFromAmounts(const Clip& clip, const EnergyOptions& options,
                                             std::span<const Vec3> amounts) {
  const Skeleton& sk = clip.skeleton;
  const int height = sk.Height();
  const double duration = clip.motion.DurationSeconds();
  const bool per_second = options.normalization == EnergyNormalization::kPerSecond;
  std::vector<JointEnergy> out(sk.joints.size());
  for (std::size_t i = 0; i < sk.joints.size(); ++i) {
    const Joint& j = sk.joints[i];
    JointEnergy& e = out[i];
    e.depth = j.depth;
    e.weight = height - j.depth;
    if (!HasRotation(j) || clip.motion.frames < 2) continue;
    if (per_second && !(duration > 0)) continue;  // no duration: nothing moved per second
    const Vec3& v = amounts[i];
    for (int k = 0; k < 3; ++k) {
      double term = e.weight * v[k] / options.range_of_motion.Get(j.name, k);
      if (per_second) term /= duration;
      e.per_axis[k] = term;
    }
    e.energy = e.per_axis[0] + e.per_axis[1] + e.per_axis[2];
  }
  return out;
}

}  // namespace motiondb
