// Automatic cut (engine/auto_cut.h) against user-picked cuts, over random same-rig splices of
// the labelled corpus: for each pair (A, B) of clips that can be blended, a random cut
// (cut_a, cut_b uniform over the valid frames, as a user might pick) and the automatic one, each
// spliced with a plain cut and with the blend (engine/blend.h, before = after = 10). Prints the
// peak joint angular acceleration (deg/s^2, BlendQuality) of each, summarised over the pairs,
// and the time ChooseCut takes on the corpus pairs and on one 10,000-frame pair.
//
//   build-bench/benchmarks/auto_cut_benchmark [PAIRS=60] [SEED=1]
//
// Not a Google Benchmark: it prints one table (BENCHMARKS.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "benchmarks/bench_corpus.h"
#include "engine/auto_cut.h"
#include "engine/blend.h"

namespace motiondb::bench {
namespace {

struct Row {
  double random_cut = 0, random_blend = 0, auto_cut = 0, auto_blend = 0;
  double random_cost = 0, auto_cost = 0;
  double seconds = 0;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / v.size();
}

int Run(int pairs, unsigned seed) {
  std::vector<Clip> clips;
  std::vector<std::string> names;
  for (const auto& p : CorpusFiles("labelled")) {
    auto c = ReadBvhFile(p);
    if (!c.ok()) continue;
    clips.push_back(std::move(c).value());
    names.push_back(p.filename().string());
  }
  if (clips.size() < 2) {
    std::fprintf(stderr, "corpus not found (set MOTIONDB_CORPUS); nothing to measure\n");
    return 1;
  }
  BlendOptions blend;  // before = after = 10
  AutoCutOptions ac;
  ac.before = blend.before;
  ac.after = blend.after;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, clips.size() - 1);
  std::vector<Row> rows;
  int tries = 0;
  while (static_cast<int>(rows.size()) < pairs && tries < 100000) {
    ++tries;
    const std::size_t ia = pick(rng), ib = pick(rng);
    if (ia == ib) continue;
    const Clip& a = clips[ia];
    const Clip& b = clips[ib];
    if (!CheckBlendCompatible(a, b).ok()) continue;
    if (a.motion.frames < blend.before + 2 || b.motion.frames < blend.after + 2) continue;
    Row row;
    BlendOptions user = blend;
    user.cut_a = std::uniform_int_distribution<int>(blend.before, a.motion.frames - 1)(rng);
    user.cut_b = std::uniform_int_distribution<int>(0, b.motion.frames - 1 - blend.after)(rng);
    auto r = Blend(a, b, user);
    if (!r.ok()) continue;
    row.random_cut = r->quality.cut_peak;
    row.random_blend = r->quality.blend_peak;
    row.random_cost = *CutCost(a, b, user.cut_a, user.cut_b, ac);
    const auto t0 = std::chrono::steady_clock::now();
    auto chosen = ChooseCut(a, b, ac);
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!chosen.ok()) continue;
    BlendOptions autoc = blend;
    autoc.cut_a = chosen->cut_a;
    autoc.cut_b = chosen->cut_b;
    auto ra = Blend(a, b, autoc);
    if (!ra.ok()) continue;
    row.auto_cut = ra->quality.cut_peak;
    row.auto_blend = ra->quality.blend_peak;
    row.auto_cost = chosen->cost;
    rows.push_back(row);
  }
  auto column = [&](double Row::*field) {
    std::vector<double> v;
    for (const Row& r : rows) v.push_back(r.*field);
    return v;
  };
  int auto_better = 0;
  for (const Row& r : rows) auto_better += r.auto_blend < r.random_blend ? 1 : 0;

  std::printf(
      "auto-cut benchmark: %zu random same-rig splices of %zu labelled corpus clips "
      "(seed %u), before = after = %d frames\n\n",
      rows.size(), clips.size(), seed, blend.before);
  std::printf("%-34s %14s %14s\n", "peak joint angular accel, deg/s^2", "median", "mean");
  const struct {
    const char* name;
    double Row::*field;
  } lines[] = {
      {"random cut, plain cut", &Row::random_cut},
      {"random cut, blend", &Row::random_blend},
      {"automatic cut, plain cut", &Row::auto_cut},
      {"automatic cut, blend", &Row::auto_blend},
  };
  for (const auto& l : lines) {
    std::printf("%-34s %14.0f %14.0f\n", l.name, Median(column(l.field)), Mean(column(l.field)));
  }
  std::printf("\npose distance at the cut (engine/auto_cut.h), file units:\n");
  std::printf("%-34s %14.2f %14.2f\n", "  random cut", Median(column(&Row::random_cost)),
              Mean(column(&Row::random_cost)));
  std::printf("%-34s %14.2f %14.2f\n", "  automatic cut", Median(column(&Row::auto_cost)),
              Mean(column(&Row::auto_cost)));
  std::printf("\nautomatic-cut blend smoother than the random-cut blend: %d of %zu splices\n",
              auto_better, rows.size());
  const std::vector<double> seconds = column(&Row::seconds);
  std::printf("ChooseCut on these pairs: median %.2f ms, max %.2f ms\n", 1e3 * Median(seconds),
              1e3 * *std::max_element(seconds.begin(), seconds.end()));

  // One 10,000-frame pair (the 65-joint clip played back and forth, two phases).
  const Clip src = LoadCorpusClip(kSixtyJointClip);
  const Clip la = LongClip(src, 10000, 0);
  const Clip lb = LongClip(src, 10000, 77);
  // Wall and CPU time: on a shared machine the wall time includes waiting for a core.
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  auto big = ChooseCut(la, lb, ac);
  const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!big.ok()) {
    std::fprintf(stderr, "10,000-frame pair: %s\n", big.status().ToString().c_str());
    return 1;
  }
  std::printf(
      "ChooseCut on a 10,000 x 10,000-frame pair (65 joints): %.0f ms CPU, %.0f ms wall, "
      "%lld pairs compared, cost %.3f\n",
      1e3 * cpu, 1e3 * s, big->compared, big->cost);
  return 0;
}

}  // namespace
}  // namespace motiondb::bench

int main(int argc, char** argv) {
  const int pairs = argc > 1 ? std::atoi(argv[1]) : 60;
  const unsigned seed = argc > 2 ? static_cast<unsigned>(std::atoi(argv[2])) : 1;
  return motiondb::bench::Run(pairs, seed);
}
