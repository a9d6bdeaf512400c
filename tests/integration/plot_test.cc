// motiondb plot (client/plot/plot_*.cc) on real corpus clips, run as the real CLI: each plot writes
// a PNG of the asked size, the pixels say what the plot claims (as many cluster colours in the bars
// as the engine finds clusters; joint dots and bones where the engine's forward kinematics projects
// them), bad input gives a clear error, and an id is fetched from a real daemon.
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "engine/bvh_reader.h"
#include "engine/kinematics.h"
#include "tests/integration/daemon_harness.h"

namespace motiondb::testing {
namespace {

using nlohmann::json;

// The plot palette (client/plot/plot_canvas.h kPalette), as 8-bit RGB.
constexpr std::array<std::array<int, 3>, 6> kPalette = {{{0xd6, 0x27, 0x28},
                                                         {0x1f, 0x77, 0xb4},
                                                         {0x2c, 0xa0, 0x2c},
                                                         {0xff, 0x7f, 0x0e},
                                                         {0x94, 0x67, 0xbd},
                                                         {0x8c, 0x56, 0x4b}}};

// A decoded PNG (cairo's reader), pixels as RGB.
class Png {
 public:
  explicit Png(const fs::path& path)
      : surface_(cairo_image_surface_create_from_png(path.c_str())) {}
  ~Png() { cairo_surface_destroy(surface_); }
  bool ok() const { return cairo_surface_status(surface_) == CAIRO_STATUS_SUCCESS; }
  int width() const { return cairo_image_surface_get_width(surface_); }
  int height() const { return cairo_image_surface_get_height(surface_); }
  std::array<int, 3> At(int x, int y) const {
    const unsigned char* row =
        cairo_image_surface_get_data(surface_) + y * cairo_image_surface_get_stride(surface_);
    const std::uint32_t p = reinterpret_cast<const std::uint32_t*>(row)[x];  // opaque ARGB32
    return {static_cast<int>((p >> 16) & 0xff), static_cast<int>((p >> 8) & 0xff),
            static_cast<int>(p & 0xff)};
  }

 private:
  cairo_surface_t* surface_;
};

fs::path Corpus(const std::string& rel) { return CorpusDir() / rel; }

// Pixels of each palette colour, exact matches, in columns [x0, x1).
std::array<int, 6> PaletteCounts(const Png& png, int x0, int x1) {
  std::array<int, 6> n{};
  for (int y = 0; y < png.height(); ++y) {
    for (int x = x0; x < x1; ++x) {
      const auto p = png.At(x, y);
      for (std::size_t c = 0; c < kPalette.size(); ++c) n[c] += p == kPalette[c] ? 1 : 0;
    }
  }
  return n;
}

TEST(PlotEnergy, BarsShowAsManyClusterColoursAsTheEngineFinds) {
  MOTIONDB_REQUIRE_CORPUS();
  TempDir dir("plot_energy");
  struct Case {
    std::string file;
    std::vector<std::string> extra;
  };
  const std::vector<Case> cases = {
      {"labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh", {}},
      {"labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh", {"--clusters", "2"}},
      {"variety/mixamo_55joint_zyx.bvh", {"--clusters", "4"}},
      {"large/cmu_01_01_fairmotion_120fps.bvh", {}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const fs::path out = dir.path() / "energy.png";
    std::vector<std::string> args = {"--json",   "plot",       "energy",  Corpus(c.file).string(),
                                     "-o",       out.string(), "--width", "1100",
                                     "--height", "640"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const CliResult r = RunCli("", args, dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // K as the engine's own analyze command finds it, independently of the plot.
    std::vector<std::string> analyze = {"--json", "analyze", Corpus(c.file).string()};
    analyze.insert(analyze.end(), c.extra.begin(), c.extra.end());
    const CliResult a = RunCli("", analyze, dir.path());
    ASSERT_EQ(a.exit_code, 0) << a.err;
    const int k = json::parse(a.out)["settings"]["k"];
    EXPECT_EQ(json::parse(r.out)["k"], k);

    Png png(out);
    ASSERT_TRUE(png.ok());
    EXPECT_EQ(png.width(), 1100);
    EXPECT_EQ(png.height(), 640);
    // The bars live left of the legend column (the rightmost 250 px).
    const auto counts = PaletteCounts(png, 0, png.width() - 260);
    int colours = 0;
    for (int n : counts) colours += n >= 30 ? 1 : 0;
    EXPECT_EQ(colours, k) << "palette pixel counts " << ::testing::PrintToString(counts);
    for (int cl = 0; cl < k; ++cl) EXPECT_GE(counts[cl], 30) << "cluster " << cl;
  }
}

TEST(PlotSkeleton, JointsAndBonesAreWhereForwardKinematicsPutsThem) {
  MOTIONDB_REQUIRE_CORPUS();
  TempDir dir("plot_skeleton");
  for (const std::string file :
       {"labelled/bandai-namco-1/dataset-1_run_normal_001.bvh", "variety/mixamo_55joint_zyx.bvh",
        "variety/cmu31_dme_example_crlf_120fps.bvh"}) {
    SCOPED_TRACE(file);
    const int frame = 10;  // the Bandai run has 24 frames
    const fs::path out = dir.path() / "pose.png";
    const CliResult r = RunCli("",
                               {"--json", "plot", "skeleton", Corpus(file).string(), "--frame",
                                std::to_string(frame), "-o", out.string()},
                               dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json j = json::parse(r.out);
    Png png(out);
    ASSERT_TRUE(png.ok());
    EXPECT_EQ(png.width(), 1000);
    EXPECT_EQ(png.height(), 600);

    auto clip = ReadBvhFile(Corpus(file));
    ASSERT_TRUE(clip.ok());
    const WorldPose pose = ComputeWorldPose(*clip, frame);
    const auto& joints = j["joints"];
    ASSERT_EQ(joints.size(), pose.joint_positions.size());
    // The plot is orthographic with one scale, in the character's own frame: lateral L = the
    // moving root's rest X turned by the pose and laid on the floor, forward F = L x Y. Front
    // x = s (P.L) + a, y = -s Y + b; side x = s (P.F) + c. Fit a, b, c from the mean and s from
    // the reported scale, then every joint must fit. A static root (Bandai's joint_Root) is
    // not drawn, so it is left out.
    const double s = j["scale"];
    ASSERT_GT(s, 0);
    const int root = std::max(0, MovingRootJoint(*clip));
    Vec3 lat = Rotate(pose.joint_rotations[root], Vec3{1, 0, 0});
    lat[1] = 0;
    const double len = std::sqrt(lat[0] * lat[0] + lat[2] * lat[2]);
    if (len < 0.2) {
      lat = {1, 0, 0};
    } else {
      lat = {lat[0] / len, 0, lat[2] / len};
    }
    const Vec3 fwd{-lat[2], 0, lat[0]};  // L x Y
    auto along = [](const Vec3& p, const Vec3& d) {
      return p[0] * d[0] + p[1] * d[1] + p[2] * d[2];
    };
    auto drawn = [&](std::size_t i) {
      return clip->skeleton.joints[i].parent >= 0 || static_cast<int>(i) == root;
    };
    double a = 0, b = 0, c = 0, n = 0;
    for (std::size_t i = 0; i < joints.size(); ++i) n += drawn(i) ? 1 : 0;
    for (std::size_t i = 0; i < joints.size(); ++i) {
      if (!drawn(i)) continue;
      const auto& p = pose.joint_positions[i];
      a += (joints[i]["front"][0].get<double>() - s * along(p, lat)) / n;
      b += (joints[i]["front"][1].get<double>() + s * p[1]) / n;
      c += (joints[i]["side"][0].get<double>() - s * along(p, fwd)) / n;
    }
    for (std::size_t i = 0; i < joints.size(); ++i) {
      if (!drawn(i)) continue;
      const auto& p = pose.joint_positions[i];
      const double fx = s * along(p, lat) + a, fy = -s * p[1] + b, sx = s * along(p, fwd) + c;
      EXPECT_NEAR(joints[i]["front"][0].get<double>(), fx, 0.01) << joints[i]["name"];
      EXPECT_NEAR(joints[i]["front"][1].get<double>(), fy, 0.01) << joints[i]["name"];
      EXPECT_NEAR(joints[i]["side"][0].get<double>(), sx, 0.01) << joints[i]["name"];
      EXPECT_NEAR(joints[i]["side"][1].get<double>(), fy, 0.01) << joints[i]["name"];
      // A dot (red root or blue joint) at the projected point, in both views.
      for (double px : {fx, sx}) {
        const auto pixel = png.At(static_cast<int>(px), static_cast<int>(fy));
        // Dots are red or blue (where they overlap, a mix of the two): saturated, unlike the
        // grey bones, the near-white panel and the white background.
        const int sat =
            std::max({pixel[0], pixel[1], pixel[2]}) - std::min({pixel[0], pixel[1], pixel[2]});
        EXPECT_GT(sat, 100) << joints[i]["name"] << " at " << px << "," << fy << ": " << pixel[0]
                            << " " << pixel[1] << " " << pixel[2];
      }
    }
    // Bones: the midpoint of every bone longer than 16 px in the front view is dark (drawn),
    // the background there would be near white.
    int checked = 0;
    for (std::size_t i = 0; i < clip->skeleton.joints.size(); ++i) {
      const int parent = clip->skeleton.joints[i].parent;
      if (parent < 0 || !drawn(static_cast<std::size_t>(parent))) continue;
      const auto& p = pose.joint_positions[i];
      const auto& q = pose.joint_positions[parent];
      const double x0 = s * along(p, lat) + a, y0 = -s * p[1] + b;
      const double x1 = s * along(q, lat) + a, y1 = -s * q[1] + b;
      if (std::hypot(x1 - x0, y1 - y0) < 16) continue;
      const auto pixel = png.At(static_cast<int>((x0 + x1) / 2), static_cast<int>((y0 + y1) / 2));
      EXPECT_LT(pixel[0] + pixel[1] + pixel[2], 3 * 200)
          << "bone to " << clip->skeleton.joints[i].name;
      ++checked;
    }
    EXPECT_GE(checked, 5);
  }
}

TEST(PlotBlend, DrawsTheFourCurvesAndNamesWhatItPlotted) {
  MOTIONDB_REQUIRE_CORPUS();
  TempDir dir("plot_blend");
  const fs::path a = Corpus("labelled/bandai-namco-1/dataset-1_walk_angry_001.bvh");
  const fs::path b = Corpus("labelled/bandai-namco-1/dataset-1_run_angry_001.bvh");
  const fs::path out = dir.path() / "blend.png";
  const CliResult r = RunCli("",
                             {"--json", "plot", "blend", a.string(), b.string(), "--cut-a", "100",
                              "--cut-b", "20", "--joint", "Hips", "--channel", "Yrotation", "-o",
                              out.string(), "--width", "900", "--height", "500"},
                             dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["joint"], "Hips");
  EXPECT_EQ(j["channel"], "Yrotation");
  EXPECT_EQ(j["t0"], 100);
  EXPECT_EQ(j["t1"], 90);
  EXPECT_EQ(j["t2"], 110);
  Png png(out);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png.width(), 900);
  EXPECT_EQ(png.height(), 500);
  // The blend (red), A (blue) and B (green) curves are in the plot area, left of the legend.
  const auto counts = PaletteCounts(png, 0, png.width() - 220);
  EXPECT_GE(counts[0], 40) << "blend curve";
  EXPECT_GE(counts[1], 20) << "A curve";
  EXPECT_GE(counts[2], 20) << "B curve";
}

TEST(PlotErrors, BadInputSaysWhatAndWhere) {
  MOTIONDB_REQUIRE_CORPUS();
  TempDir dir("plot_errors");
  const std::string walk = Corpus("labelled/bandai-namco-1/dataset-1_walk_normal_001.bvh").string();
  const std::string out = (dir.path() / "x.png").string();
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"plot", "skeleton", walk, "--frame", "100000", "-o", out}, 2, "--frame 100000 is outside"},
      {{"plot", "skeleton", walk, "--up", "w", "-o", out}, 2, "--up"},
      {{"plot", "energy", "/no/such/clip.bvh", "-o", out},
       2,
       "/no/such/clip.bvh: No such file or directory"},
      {{"plot", "energy", (TestDataDir() / "server" / "bad_channel.bvh").string(), "-o", out},
       2,
       "bad_channel.bvh:"},
      {{"plot", "energy", walk, "--width", "10", "-o", out}, 2, "at least 400 x 300"},
      {{"plot", "energy", walk, "-o", (dir.path() / "no_dir" / "x.png").string()},
       1,
       "cannot write"},
      {{"plot", "blend", walk, walk, "--cut-a", "5", "--cut-b", "0", "-o", out}, 2, "cut_a"},
      {{"plot", "blend", walk, walk, "--cut-a", "50", "--cut-b", "0", "--joint", "Nope", "-o", out},
       2,
       "no joint named 'Nope'"},
      {{"plot", "blend", walk, walk, "--cut-a", "50", "--cut-b", "0", "--joint", "Hips",
        "--channel", "Wrotation", "-o", out},
       2,
       "has no channel 'Wrotation'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(::testing::PrintToString(c.args));
    const CliResult r = RunCli("", c.args, dir.path());
    EXPECT_EQ(r.exit_code, c.code) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
}

TEST(PlotRemote, AStoredClipIdIsFetchedFromTheServer) {
  MOTIONDB_REQUIRE_CORPUS();
  TempDir dir("plot_remote");
  Daemon d(dir.path() / "db.sqlite", dir.path() / "daemon.log");
  ASSERT_TRUE(d.Start());
  const std::string file = Corpus("variety/mixamo_55joint_zyx.bvh").string();
  const CliResult up = RunCli(d.address(), {"--json", "upload", file}, dir.path());
  ASSERT_EQ(up.exit_code, 0) << up.err;
  const std::string id = json::parse(up.out)["id"];
  const fs::path remote = dir.path() / "remote.png", local = dir.path() / "local.png";
  CliResult r = RunCli(
      d.address(), {"plot", "skeleton", id, "--frame", "3", "--title", "t", "-o", remote.string()},
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("", {"plot", "skeleton", file, "--frame", "3", "--title", "t", "-o", local.string()},
             dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The same clip drawn the same way: the same pixels.
  EXPECT_EQ(ReadFile(remote), ReadFile(local));
  r = RunCli(d.address(), {"plot", "energy", std::string(64, 'a'), "-o", remote.string()},
             dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace motiondb::testing
