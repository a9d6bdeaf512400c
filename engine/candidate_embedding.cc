#include "engine/candidate_embedding.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "engine/raw_bytes.h"

namespace motiondb {

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

// Eigen-decomposition of a symmetric n x n matrix `a` (row-major, destroyed) by cyclic Jacobi
// rotations. Returns eigenvalues; `vectors` gets the eigenvectors as columns.
std::vector<double> SymmetricEigen(std::vector<double>& a, int n, std::vector<double>& vectors) {
  vectors.assign(static_cast<std::size_t>(n) * n, 0.0);
  for (int i = 0; i < n; ++i) vectors[i * n + i] = 1;
  auto at = [&](int r, int c) -> double& { return a[static_cast<std::size_t>(r) * n + c]; };
  for (int sweep = 0; sweep < 60; ++sweep) {
    double off = 0, diag = 0;
    for (int p = 0; p < n; ++p) {
      diag += at(p, p) * at(p, p);
      for (int q = p + 1; q < n; ++q) off += at(p, q) * at(p, q);
    }
    if (off <= 1e-22 * std::max(diag, 1e-300)) break;
    for (int p = 0; p < n; ++p) {
      for (int q = p + 1; q < n; ++q) {
        const double apq = at(p, q);
        if (std::abs(apq) < 1e-300) continue;
        const double theta = (at(q, q) - at(p, p)) / (2 * apq);
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1);
        const double s = t * c;
        for (int k = 0; k < n; ++k) {  // columns p, q
          const double akp = at(k, p), akq = at(k, q);
          at(k, p) = c * akp - s * akq;
          at(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {  // rows p, q
          const double apk = at(p, k), aqk = at(q, k);
          at(p, k) = c * apk - s * aqk;
          at(q, k) = s * apk + c * aqk;
        }
        for (int k = 0; k < n; ++k) {
          double& vkp = vectors[static_cast<std::size_t>(k) * n + p];
          double& vkq = vectors[static_cast<std::size_t>(k) * n + q];
          const double x = vkp, y = vkq;
          vkp = c * x - s * y;
          vkq = s * x + c * y;
        }
      }
    }
  }
  std::vector<double> values(n);
  for (int i = 0; i < n; ++i) values[i] = at(i, i);
  return values;
}

int GroupOf(int i) {
  for (int g = kFeatureGroupCount - 1; g >= 0; --g) {
    if (i >= GroupOffset(static_cast<FeatureGroup>(g))) return g;
  }
  return 0;
}

using raw::Get;  // engine/raw_bytes.h: the file is read by the same build on this machine
using raw::Put;

constexpr std::uint32_t kMagic = 0x4d444345;  // "ECDM"
constexpr std::uint32_t kFormat = 2;          // 2: the feature code's ranges

}  // namespace

Result<CandidateEmbedding> CandidateEmbedding::Fit(std::span<const std::vector<double>> sample,
                                                   int dims) {
  const int n = FlatFeatureSize();
  if (sample.size() < 2) return InvalidArgument("embedding needs at least 2 sample vectors");
  if (dims < 1 || dims > n) {
    return InvalidArgument("embedding dims must be 1.." + std::to_string(n) + ", got " +
                           std::to_string(dims));
  }
  for (const auto& v : sample) {
    if (static_cast<int>(v.size()) != n) {
      return InvalidArgument("embedding sample vector has " + std::to_string(v.size()) +
                             " features, expected " + std::to_string(n));
    }
  }
  CandidateEmbedding e;
  e.dims_ = dims;
  e.size_ = n;
  e.scales_ = LibraryScales(sample);

  // Group weights: 1 / median Euclidean group distance over pairs of (up to) 512 entries.
  const std::size_t m = std::min<std::size_t>(sample.size(), 512);
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    const int off = GroupOffset(static_cast<FeatureGroup>(g));
    const int len = kGroupSizes[g];
    std::vector<double> d;
    for (std::size_t i = 0; i < m; ++i) {
      const auto& a = sample[i * sample.size() / m];
      for (std::size_t j = i + 1; j < m; ++j) {
        const auto& b = sample[j * sample.size() / m];
        double s = 0;
        for (int k = off; k < off + len; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
        d.push_back(std::sqrt(s));
      }
    }
    // Raised to the ranking's floor (ranking.h GroupScaleFloor), as the fused distance is.
    const double med =
        std::max(Median(std::move(d)), GroupScaleFloor(static_cast<FeatureGroup>(g)));
    e.group_weight_[g] = med > 0 ? kGroupWeights[g] / med : 0.0;
  }

  // Covariance of the weighted vectors.
  std::vector<double> w(n);
  e.mean_.assign(n, 0.0);
  for (const auto& v : sample) {
    for (int k = 0; k < n; ++k) e.mean_[k] += v[k] * e.group_weight_[GroupOf(k)];
  }
  for (double& x : e.mean_) x /= static_cast<double>(sample.size());
  std::vector<double> cov(static_cast<std::size_t>(n) * n, 0.0);
  for (const auto& v : sample) {
    for (int k = 0; k < n; ++k) w[k] = v[k] * e.group_weight_[GroupOf(k)] - e.mean_[k];
    for (int r = 0; r < n; ++r) {
      if (w[r] == 0) continue;
      double* row = &cov[static_cast<std::size_t>(r) * n];
      for (int c = r; c < n; ++c) row[c] += w[r] * w[c];
    }
  }
  for (int r = 0; r < n; ++r) {
    for (int c = r + 1; c < n; ++c) cov[static_cast<std::size_t>(c) * n + r] = cov[r * n + c];
  }
  // The feature code: each feature's sample range, widened so that most of the library's
  // values (the sample is a few thousand of them) fall inside.
  e.code_lo_.resize(n);
  e.code_step_.resize(n);
  for (int k = 0; k < n; ++k) {
    double lo = sample[0][k], hi = lo;
    for (const auto& v : sample) {
      lo = std::min(lo, v[k]);
      hi = std::max(hi, v[k]);
    }
    const double pad = 0.05 * (hi - lo);
    e.code_lo_[k] = lo - pad;
    e.code_step_[k] = hi > lo ? (hi - lo + 2 * pad) / 255.0 : 0.0;
  }

  std::vector<double> vectors;
  const std::vector<double> values = SymmetricEigen(cov, n, vectors);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return values[a] > values[b]; });
  e.basis_.resize(static_cast<std::size_t>(dims) * n);
  for (int d = 0; d < dims; ++d) {
    for (int k = 0; k < n; ++k)
      e.basis_[static_cast<std::size_t>(d) * n + k] = vectors[k * n + order[d]];
  }
  return e;
}

void CandidateEmbedding::ProjectInto(std::span<const double> features, std::span<float> out) const {
  std::vector<double> w(size_);
  for (int k = 0; k < size_; ++k) {
    const double x = k < static_cast<int>(features.size()) ? features[k] : 0.0;
    w[k] = x * group_weight_[GroupOf(k)] - mean_[k];
  }
  for (int d = 0; d < dims_ && d < static_cast<int>(out.size()); ++d) {
    const double* row = &basis_[static_cast<std::size_t>(d) * size_];
    double s = 0;
    for (int k = 0; k < size_; ++k) s += row[k] * w[k];
    out[d] = static_cast<float>(s);
  }
}

std::vector<float> CandidateEmbedding::Project(std::span<const double> features) const {
  std::vector<float> out(dims_);
  ProjectInto(features, out);
  return out;
}

void CandidateEmbedding::Encode(std::span<const double> features,
                                std::span<std::uint8_t> code) const {
  for (int k = 0; k < size_ && k < static_cast<int>(code.size()); ++k) {
    const double x = k < static_cast<int>(features.size()) ? features[k] : 0.0;
    const double step = code_step_[k];
    const double q = step > 0 ? std::round((x - code_lo_[k]) / step) : 0.0;
    code[k] = static_cast<std::uint8_t>(std::clamp(q, 0.0, 255.0));
  }
}

void CandidateEmbedding::Decode(std::span<const std::uint8_t> code, std::span<double> out) const {
  for (int k = 0; k < size_ && k < static_cast<int>(out.size()); ++k) {
    out[k] = code_lo_[k] + code_step_[k] * (k < static_cast<int>(code.size()) ? code[k] : 0);
  }
}

double CandidateEmbedding::ApproxFusedDistance(std::span<const double> query,
                                               std::span<const std::uint8_t> code) const {
  double buffer[256];  // FlatFeatureSize() is 213: no allocation per candidate
  std::vector<double> heap;
  std::span<double> decoded(buffer, static_cast<std::size_t>(size_));
  if (size_ > 256) {
    heap.resize(size_);
    decoded = heap;
  }
  Decode(code, decoded);
  return FusedDistance(query, decoded, scales_);
}

CandidateEmbedding::ApproxQuery CandidateEmbedding::PrepareApprox(
    std::span<const double> query) const {
  ApproxQuery q;
  q.embedding_ = this;
  q.query_.assign(query.begin(), query.end());
  if (static_cast<int>(query.size()) != size_ || size_ != FlatFeatureSize()) {
    return q;
  }
  q.offset_.resize(size_);
  q.step_.resize(size_);
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    const int off = GroupOffset(static_cast<FeatureGroup>(g));
    const double inv = kGroupWeights[g] / scales_.group[g];  // as FusedDistance weighs
    for (int k = off; k < off + kGroupSizes[g]; ++k) {
      q.offset_[k] = static_cast<float>((query[k] - code_lo_[k]) * inv);
      q.step_[k] = static_cast<float>(code_step_[k] * inv);
    }
  }
  return q;
}

namespace {

// Sums with eight independent lanes: no loop-carried dependency on one accumulator, and a
// shape gcc and clang vectorise without -ffast-math.
constexpr int kLanes = 8;
float SumAbs(const float* x, int n) {
  float lane[kLanes] = {};
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    for (int j = 0; j < kLanes; ++j) lane[j] += std::fabs(x[i + j]);
  }
  float s = 0;
  for (; i < n; ++i) s += std::fabs(x[i]);
  for (int j = 0; j < kLanes; ++j) s += lane[j];
  return s;
}
float SumSquares(const float* x, int n) {
  float lane[kLanes] = {};
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    for (int j = 0; j < kLanes; ++j) lane[j] += x[i + j] * x[i + j];
  }
  float s = 0;
  for (; i < n; ++i) s += x[i] * x[i];
  for (int j = 0; j < kLanes; ++j) s += lane[j];
  return s;
}

}  // namespace

double CandidateEmbedding::ApproxQuery::Distance(std::span<const std::uint8_t> code) const {
  const int n = static_cast<int>(offset_.size());
  if (n == 0 || static_cast<int>(code.size()) < n) {
    return embedding_ ? embedding_->ApproxFusedDistance(query_, code) : 0.0;
  }
  // The scaled difference of every feature, then each group's L1 (kEnergy) or L2 norm; the
  // scales are folded in, so the fused sum is the plain sum of the norms.
  float diff[256];
  std::vector<float> heap;
  float* d = diff;
  if (n > 256) {
    heap.resize(n);
    d = heap.data();
  }
  const float* off = offset_.data();
  const float* step = step_.data();
  const std::uint8_t* c = code.data();
  for (int k = 0; k < n; ++k) d[k] = off[k] - step[k] * static_cast<float>(c[k]);
  float total = 0;
  int at = 0;  // the group's offset (GroupOffset)
  for (int g = 0; g < kFeatureGroupCount; ++g) {
    if (g == static_cast<int>(FeatureGroup::kEnergy)) {
      total += SumAbs(d + at, kGroupSizes[g]);
    } else {
      total += std::sqrt(SumSquares(d + at, kGroupSizes[g]));
    }
    at += kGroupSizes[g];
  }
  return total;
}

std::string CandidateEmbedding::Serialize() const {
  std::string out;
  Put(out, kMagic);
  Put(out, kFormat);
  Put(out, static_cast<std::int32_t>(dims_));
  Put(out, static_cast<std::int32_t>(size_));
  for (double s : scales_.group) Put(out, s);
  for (double g : group_weight_) Put(out, g);
  for (double x : mean_) Put(out, x);
  for (double x : basis_) Put(out, x);
  for (double x : code_lo_) Put(out, x);
  for (double x : code_step_) Put(out, x);
  return out;
}

Result<CandidateEmbedding> CandidateEmbedding::Deserialize(std::string_view in) {
  std::uint32_t magic = 0, format = 0;
  std::int32_t dims = 0, size = 0;
  if (!Get(in, magic) || magic != kMagic || !Get(in, format) || format != kFormat ||
      !Get(in, dims) || !Get(in, size)) {
    return InvalidArgument("not a candidate embedding (bad header)");
  }
  if (size != FlatFeatureSize() || dims < 1 || dims > size) {
    return InvalidArgument("candidate embedding for another feature layout (" +
                           std::to_string(size) + " features, " + std::to_string(dims) + " dims)");
  }
  CandidateEmbedding e;
  e.dims_ = dims;
  e.size_ = size;
  bool ok = true;
  for (double& s : e.scales_.group) ok = ok && Get(in, s);
  for (double& g : e.group_weight_) ok = ok && Get(in, g);
  e.mean_.resize(size);
  for (double& x : e.mean_) ok = ok && Get(in, x);
  e.basis_.resize(static_cast<std::size_t>(dims) * size);
  for (double& x : e.basis_) ok = ok && Get(in, x);
  e.code_lo_.resize(size);
  e.code_step_.resize(size);
  for (double& x : e.code_lo_) ok = ok && Get(in, x);
  for (double& x : e.code_step_) ok = ok && Get(in, x);
  if (!ok || !in.empty()) return InvalidArgument("candidate embedding is truncated or too long");
  return e;
}

}  // namespace motiondb
