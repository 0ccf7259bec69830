// darkslam run --save-map / --load-map / --localize-only end to end on a small rendered
// sequence (two laps of the room), and the errors the options give.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "eval/evaluate.h"
#include "io/state_log.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

std::string exe() { return test::darkslam_exe().string(); }

// Renders `frames` frames of the room (two laps of the rectangle, bright) into dir/name.
fs::path render(const test::TempDir& dir, const std::string& name, int frames) {
  const fs::path out = dir / name;
  const auto r = test::run_command(exe() + " render --scene room --trajectory rectangle --laps 2 --preset bright --frames " +
                                   std::to_string(frames) + " --seed 1 --quiet --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out;
}

}  // namespace

// Lap one builds and saves a map; lap two, loaded with --localize-only, is localized in it
// (in its frame) without adding keyframes.
TEST(MapCli, SavedMapLocalizesTheSecondLap) {
  test::TempDir dir;
  const fs::path seq = render(dir, "room", 200);  // 100 frames per lap
  const fs::path map_file = dir / "maps" / "lap1.dsm";
  auto r = test::run_command(exe() + " run --dataset " + seq.string() + " --out " + (dir / "lap1").string() +
                             " --max-frames 100 --no-mapping-thread --seed 3 -q --save-map " + map_file.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::is_regular_file(map_file)) << r.output;
  const auto j1 = nlohmann::json::parse(io::read_file(dir / "lap1" / "summary.json"));
  ASSERT_TRUE(j1.contains("saved_map")) << j1.dump(2);
  EXPECT_EQ(j1["saved_map"]["bytes"], fs::file_size(map_file));
  const size_t saved_kfs = j1["saved_map"]["keyframes"];
  ASSERT_GT(saved_kfs, 5u);
  EXPECT_EQ(j1["frames"], 100);

  r = test::run_command(exe() + " run --dataset " + seq.string() + " --out " + (dir / "lap2").string() +
                        " --start-frame 100 --load-map " + map_file.string() + " --localize-only --seed 3 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("frames localized in it"), std::string::npos) << r.output;
  const auto j2 = nlohmann::json::parse(io::read_file(dir / "lap2" / "summary.json"));
  EXPECT_EQ(j2["frames"], 100);
  EXPECT_EQ(j2["start_frame"], 100);
  ASSERT_TRUE(j2.contains("loaded_map")) << j2.dump(2);
  EXPECT_EQ(j2["loaded_map"]["file"], map_file.string());
  EXPECT_EQ(j2["loaded_map"]["keyframes"], saved_kfs);
  EXPECT_EQ(j2["loaded_map"]["localize_only"], true);
  const size_t localized = j2["loaded_map"]["frames_localized"];
  EXPECT_GE(localized, 80u) << "most of lap two is localized in the loaded map";
  EXPECT_EQ(j2["keyframes"], saved_kfs) << "no keyframe added";
  EXPECT_EQ(j2["mapping"]["keyframes_processed"], 0);
  EXPECT_EQ(j2["final_bundle_adjustment"]["maps"], 0) << "the loaded map is not adjusted";
  EXPECT_EQ(j2["maps"], 1);

  // Every frame is of lap two and in map 0 (no new map).
  const auto states = io::read_state_log(dir / "lap2" / "states.txt");
  ASSERT_EQ(states.size(), 100u);
  EXPECT_EQ(states.front().t_ns, 5'000'000'000);  // frame 100 at 20 Hz
  for (const auto& s : states) EXPECT_EQ(s.map_id, 0);

  // The poses are in the loaded map's frame: a lap-two pose lies where the lap-one pose of the
  // same place (100 frames earlier) lies, up to the hand-held shake between the laps.
  const auto lap1 = io::read_trajectory(dir / "lap1" / "trajectory.txt", io::TrajectoryFormat::Tum);
  const auto lap2 = io::read_trajectory(dir / "lap2" / "trajectory.txt", io::TrajectoryFormat::Tum);
  std::map<int64_t, Vec3> lap1_at;
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (const auto& p : lap1) {
    lap1_at[p.t_ns] = p.T_w_c.translation();
    lo = lo.cwiseMin(p.T_w_c.translation());
    hi = hi.cwiseMax(p.T_w_c.translation());
  }
  const double extent = (hi - lo).norm();
  ASSERT_GT(extent, 0);
  std::vector<double> gaps;
  for (const auto& p : lap2) {
    const auto it = lap1_at.find(p.t_ns - 5'000'000'000);
    if (it != lap1_at.end()) gaps.push_back((p.T_w_c.translation() - it->second).norm() / extent);
  }
  ASSERT_GT(gaps.size(), 50u);
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<long>(gaps.size() / 2), gaps.end());
  EXPECT_LT(gaps[gaps.size() / 2], 0.05) << "median distance to the lap-one pose of the same place, / extent";

  // And they are right: scored against the ground truth over lap two.
  eval::EvalOptions eo;
  eo.frames = eval::TimeSpan{states.front().t_ns, states.back().t_ns};
  const auto gt = io::read_trajectory(seq / "groundtruth.txt", io::TrajectoryFormat::Tum);
  const auto result = eval::evaluate(lap2, gt, eo);
  EXPECT_GT(result.cr.cr_t, 0.8) << "CR-T of lap two";
}

// A map of 5 keyframes or fewer is started again when tracking is lost in it during mapping
// (ORB-SLAM2 resets), but a loaded one is the map to localize in, whatever its size.
TEST(MapCli, SmallLoadedMapStillRelocalizes) {
  test::TempDir dir;
  const fs::path seq = render(dir, "room", 200);
  const fs::path map_file = dir / "small.dsm";
  auto r = test::run_command(exe() + " run --dataset " + seq.string() + " --out " + (dir / "map").string() +
                             " --max-frames 10 --no-mapping-thread --seed 3 -q --save-map " + map_file.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j1 = nlohmann::json::parse(io::read_file(dir / "map" / "summary.json"));
  const size_t kfs = j1["saved_map"]["keyframes"];
  ASSERT_GE(kfs, 2u) << r.output;
  ASSERT_LE(kfs, 5u) << "the case needs a map of 5 keyframes or fewer; make --max-frames smaller";
  r = test::run_command(exe() + " run --dataset " + seq.string() + " --out " + (dir / "loc").string() +
                        " --max-frames 40 --load-map " + map_file.string() + " --localize-only --seed 3 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j2 = nlohmann::json::parse(io::read_file(dir / "loc" / "summary.json"));
  EXPECT_GE(j2["loaded_map"]["frames_localized"].get<size_t>(), 10u) << r.output;
  EXPECT_EQ(j2["maps"], 1);
}

TEST(MapCli, OptionErrors) {
  test::TempDir dir;
  // --localize-only needs --load-map: a usage error.
  auto r = test::run_command(exe() + " run --dataset x --out " + (dir / "o").string() + " --localize-only");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--load-map"), std::string::npos) << r.output;

  const fs::path seq = render(dir, "tiny", 3);
  // A corrupt map file: exit 1, the file named.
  test::write_file(dir / "bad.dsm", "DSLAMMAP this is not really a map");
  r = test::run_command(exe() + " run --dataset " + seq.string() + " --out " + (dir / "o").string() +
                        " --load-map " + (dir / "bad.dsm").string() + " -q");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("map " + (dir / "bad.dsm").string() + ": "), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o" / "trajectory.txt"));
  // A missing one.
  r = test::run_command(exe() + " run --dataset " + seq.string() + " --out " + (dir / "o").string() +
                        " --load-map " + (dir / "none.dsm").string() + " -q");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("map file not found: " + (dir / "none.dsm").string()), std::string::npos) << r.output;

  // A map of another camera (the same frames, another focal length) is refused.
  r = test::run_command(exe() + " run --dataset " + seq.string() + " --out " + (dir / "a").string() +
                        " -q --save-map " + (dir / "tiny.dsm").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(dir / "tiny.dsm"));
  test::write_file(dir / "other.yaml", "%YAML:1.0\nCamera.fx: 500\nCamera.fy: 500\nCamera.cx: 319.5\n"
                                       "Camera.cy: 239.5\n");
  r = test::run_command(exe() + " run --dataset " + seq.string() + " --config " + (dir / "other.yaml").string() +
                        " --out " + (dir / "b").string() + " -q --load-map " + (dir / "tiny.dsm").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("built for another camera"), std::string::npos) << r.output;
}
