// darkslam run end to end: outputs, their consistency, and bad input.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>
#include <vector>
#include <nlohmann/json.hpp>

#include "io/state_log.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {
std::string exe() { return test::darkslam_exe().string(); }
std::string tum() { return (test::shared_dir() / "data" / "tum_fr1_rpy").string(); }
// fr1_rpy's camera.yaml with `extra` settings lines appended, written to `file`.
fs::path tum_settings_with(const fs::path& file, const std::string& extra) {
  test::write_file(file, io::read_file(fs::path(tum()) / "camera.yaml") + "\n" + extra + "\n");
  return file;
}
// Checks that trajectory t holds every OK frame of `maps` (the state log's map ids) and otherwise
// only frames placed when one of them initialized: its reference frame and ROTATION_ONLY frames,
// of that map, before its first OK frame. Returns how many of those it holds.
size_t expect_ok_and_placed_frames(const io::Trajectory& t, const std::vector<io::FrameStateRecord>& states,
                                   const std::set<int>& maps) {
  std::map<int64_t, io::FrameStateRecord> at;
  std::map<int, int64_t> first_ok;
  size_t ok = 0;
  for (const auto& s : states) {
    at[s.t_ns] = s;
    if (s.state != io::TrackingState::Ok || !maps.count(s.map_id)) continue;
    ++ok;
    if (!first_ok.count(s.map_id)) first_ok[s.map_id] = s.t_ns;
  }
  size_t ok_lines = 0, placed = 0;
  for (const auto& p : t) {
    if (!at.count(p.t_ns)) {
      ADD_FAILURE() << "trajectory stamp " << p.t_ns << " is no frame of the state log";
      continue;
    }
    const auto& s = at[p.t_ns];
    EXPECT_TRUE(maps.count(s.map_id)) << "frame of map " << s.map_id << " at " << p.t_ns;
    if (s.state == io::TrackingState::Ok) {
      ++ok_lines;
      continue;
    }
    ++placed;
    EXPECT_TRUE(s.state == io::TrackingState::NotInitialized || s.state == io::TrackingState::RotationOnly)
        << io::to_string(s.state) << " at " << p.t_ns;
    EXPECT_TRUE(first_ok.count(s.map_id) && p.t_ns < first_ok[s.map_id]) << "placed after its map's first OK frame";
  }
  EXPECT_EQ(ok_lines, ok) << "every OK frame, once";
  return placed;
}
}  // namespace

TEST(RunCli, WritesPerFrameTrajectoryStatesKeyframesAndSummary) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const auto r = test::run_command(exe() + " run --dataset tum:" + tum() + " --config " + tum() +
                                   "/camera.yaml --enhancer gamma:2 --out " + (dir / "out").string() +
                                   " --max-frames 150 --no-mapping-thread --seed 3 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ms per frame"), std::string::npos) << r.output;
  const auto states = io::read_state_log(dir / "out" / "states.txt");
  ASSERT_EQ(states.size(), 150u);
  const auto traj = io::read_trajectory(dir / "out" / "trajectory.txt", io::TrajectoryFormat::Tum);
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  ASSERT_TRUE(j["trajectory_map"].is_number()) << j.dump();
  const int map_id = j["trajectory_map"];
  size_t ok = 0, ok_in_map = 0;
  for (const auto& s : states) {
    ok += s.state == io::TrackingState::Ok;
    ok_in_map += s.state == io::TrackingState::Ok && s.map_id == map_id;
  }
  EXPECT_GT(ok, 0u);
  // One trajectory line per OK frame of the trajectory's map, in the state log's order; before
  // the first, the map's reference frame (NOT_INITIALIZED, at the origin) and the ROTATION_ONLY
  // frames that rotated about it.
  std::map<int64_t, io::TrackingState> state_at;
  for (const auto& s : states) state_at[s.t_ns] = s.state;
  size_t ok_lines = 0, before = 0;
  for (size_t k = 0; k < traj.size(); ++k) {
    ASSERT_TRUE(state_at.count(traj[k].t_ns)) << traj[k].t_ns;
    const io::TrackingState st = state_at[traj[k].t_ns];
    if (k > 0) EXPECT_LT(traj[k - 1].t_ns, traj[k].t_ns);
    if (st == io::TrackingState::Ok) {
      ++ok_lines;
      continue;
    }
    EXPECT_EQ(ok_lines, 0u) << "a frame without OK after the map's first OK frame";
    EXPECT_TRUE(before == 0 ? st == io::TrackingState::NotInitialized : st == io::TrackingState::RotationOnly)
        << io::to_string(st);
    if (before++ == 0) EXPECT_LT(traj[k].T_w_c.translation().norm(), 1e-9) << "the reference frame is the origin";
  }
  EXPECT_EQ(ok_lines, ok_in_map) << "one trajectory line per OK frame of the trajectory's map";
  EXPECT_GE(before, 1u) << "the reference frame";
  EXPECT_GT(io::read_trajectory(dir / "out" / "keyframes.txt", io::TrajectoryFormat::Tum).size(), 1u);
  EXPECT_EQ(j["frames"], 150);
  EXPECT_EQ(j["frames_tracked"], ok);
  EXPECT_EQ(j["enhancer"], "gamma:g=2");
  for (const char* stage : {"read", "enhance", "extract", "track", "total", "latency"}) {
    ASSERT_TRUE(j["timing_ms"].contains(stage)) << stage;
    for (const char* stat : {"median", "mean", "p95"}) EXPECT_TRUE(j["timing_ms"][stage][stat].is_number());
  }
  // Decoding a PNG takes time; it is measured apart from the frame's latency (from the decoded image).
  EXPECT_GT(j["timing_ms"]["read"]["median"].get<double>(), 0.0);
  EXPECT_TRUE(j["time_to_initialize_s"].is_number());
  // The final global bundle adjustment ran over the trajectory's map before it was written.
  EXPECT_EQ(j["final_bundle_adjustment"]["maps"], 1) << j.dump();
  EXPECT_EQ(j["final_bundle_adjustment"]["keyframes"], j["keyframes"]) << j.dump();
  EXPECT_GT(j["final_bundle_adjustment"]["points"], 0) << j.dump();
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

// A run that starts a second map writes each map's frames to its own file (maps do not share a
// frame): trajectory.txt holds the map that tracked the most frames, trajectory_map<id>.txt the
// other, and every line is an OK frame of that map in the state log. (Without relocalization
// and without loop closing, which would merge the maps, the blackout leaves two maps.)
// An exception in a worker thread (injected through DARKSLAM_INJECT_FAULT, see slam/worker.h)
// stops the run with a clear error and exit 1, and the outputs written are complete files for
// the frames up to there.
TEST(RunCli, AWorkerThreadsExceptionStopsTheRunWithValidOutputs) {
  DARKSLAM_REQUIRE_SHARED();
  for (const std::string worker : {"local mapping", "loop closing"}) {
    test::TempDir dir;
    const auto r = test::run_command("DARKSLAM_INJECT_FAULT='" + worker + ":3' " + exe() + " run --dataset tum:" + tum() +
                                     " --out " + (dir / "out").string() + " --max-frames 200 --seed 1 -q");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("the " + worker + " thread failed: injected fault"), std::string::npos) << r.output;
    const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
    EXPECT_NE(j.value("failure", "").find(worker), std::string::npos) << j.dump();
    const auto states = io::read_state_log(dir / "out" / "states.txt");
    EXPECT_EQ(j["frames"], states.size());
    EXPECT_LT(states.size(), 200u) << "the run stopped at the failure";
    EXPECT_NO_THROW(io::read_trajectory(dir / "out" / "trajectory.txt", io::TrajectoryFormat::Tum));
  }
}

// fr1_rpy's first frames turn the camera with little translation: before the map starts, frames
// whose pair with the initialization's reference is a pure rotation are ROTATION_ONLY. When that
// reference becomes the first keyframe, they enter trajectory.txt at its position (the origin),
// rotated as the rotation model measured: as far from the reference as the ground truth says.
TEST(RunCli, RotationOnlyFramesArePlacedAtTheReferenceWhenTheMapStarts) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const auto r = test::run_command(exe() + " run --dataset " + tum() + " --config " + tum() + "/camera.yaml --out " +
                                   (dir / "out").string() + " --max-frames 80 --no-mapping-thread --seed 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto states = io::read_state_log(dir / "out" / "states.txt");
  const auto traj = io::read_trajectory(dir / "out" / "trajectory.txt", io::TrajectoryFormat::Tum);
  const auto gt = io::read_trajectory(fs::path(tum()) / "groundtruth.txt", io::TrajectoryFormat::Tum);
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  ASSERT_FALSE(traj.empty());
  auto gt_near = [&](int64_t t_ns) {
    return *std::min_element(gt.begin(), gt.end(), [t_ns](const auto& a, const auto& b) {
      return std::llabs(a.t_ns - t_ns) < std::llabs(b.t_ns - t_ns);
    });
  };
  auto angle_deg = [](const Mat33& R) { return Eigen::AngleAxisd(R).angle() * 180.0 / M_PI; };
  std::map<int64_t, io::TrackingState> state_at;
  for (const auto& st : states) state_at[st.t_ns] = st.state;
  const auto& origin = traj.front();  // the reference frame
  EXPECT_EQ(state_at[origin.t_ns], io::TrackingState::NotInitialized);
  EXPECT_LT(origin.T_w_c.translation().norm(), 1e-9);
  const Mat33 R_gt_origin = gt_near(origin.t_ns).T_w_c.rotation();
  size_t placed = 0;
  for (const auto& p : traj) {
    if (state_at[p.t_ns] != io::TrackingState::RotationOnly) continue;
    ++placed;
    EXPECT_LT((p.T_w_c.translation() - origin.T_w_c.translation()).norm(), 1e-9) << "at the reference's centre";
    // The rotation from the reference's camera to this one, estimated and true (the ground truth's
    // orientations are the camera's axes: darkslam eval --rot-from orientations aligns them).
    const Mat33 R_est = origin.T_w_c.rotation().transpose() * p.T_w_c.rotation();
    const Mat33 R_true = R_gt_origin.transpose() * gt_near(p.t_ns).T_w_c.rotation();
    const double truth = angle_deg(R_true);
    EXPECT_GT(truth, 1.0) << "the camera turned";
    EXPECT_LT(angle_deg(R_est.transpose() * R_true), 0.5 + 0.2 * truth) << "frame at " << p.t_ns;
  }
  EXPECT_GE(placed, 2u) << "rotation-only frames about the map's reference";
  EXPECT_EQ(j["frames_before_initialization"].get<size_t>(), placed + 1);
}

TEST(RunCli, EveryMapGetsItsOwnTrajectoryFile) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const fs::path config = tum_settings_with(dir / "settings.yaml", "DarkSLAM.tracking.relocalize: 0");
  const auto r = test::run_command(exe() + " run --dataset tum:" + tum() + " --config " + config.string() + " --out " +
                                   (dir / "out").string() +
                                   " --max-frames 200 --blackout 2:2 --no-mapping-thread --no-loop-closing --seed 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto states = io::read_state_log(dir / "out" / "states.txt");
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  ASSERT_GE(j["maps"].get<int>(), 2) << "the blackout should have started a new map\n" << r.output;
  std::map<int, std::vector<int64_t>> ok_by_map;
  for (const auto& s : states) {
    if (s.state == io::TrackingState::Ok) ok_by_map[s.map_id].push_back(s.t_ns);
  }
  ASSERT_EQ(ok_by_map.size(), 2u) << r.output;
  const int main_map = j["trajectory_map"];
  ASSERT_EQ(j["other_map_trajectories"].size(), 1u);
  const int other_map = j["other_map_trajectories"][0]["map"];
  EXPECT_GE(ok_by_map[main_map].size(), ok_by_map[other_map].size()) << "trajectory.txt is the longest map";
  const auto stamps = [](const io::Trajectory& t) {
    std::vector<int64_t> v;
    for (const auto& p : t) v.push_back(p.t_ns);
    return v;
  };
  const auto main_traj = io::read_trajectory(dir / "out" / "trajectory.txt", io::TrajectoryFormat::Tum);
  const fs::path other = dir / "out" / ("trajectory_map" + std::to_string(other_map) + ".txt");
  const auto other_traj = io::read_trajectory(other, io::TrajectoryFormat::Tum);
  // Each map's frames in its own file, in time order: its OK frames and those placed at its start.
  const size_t placed = expect_ok_and_placed_frames(main_traj, states, {main_map}) +
                        expect_ok_and_placed_frames(other_traj, states, {other_map});
  EXPECT_EQ(placed, j["frames_before_initialization"].get<size_t>());
  for (const auto* t : {&main_traj, &other_traj}) {
    const auto v = stamps(*t);
    EXPECT_TRUE(std::is_sorted(v.begin(), v.end()));
  }
  EXPECT_TRUE(fs::exists(dir / "out" / ("keyframes_map" + std::to_string(other_map) + ".txt")));
  EXPECT_NE(r.output.find("trajectory.txt holds map " + std::to_string(main_map)), std::string::npos) << r.output;
}

// Issue 19: a map started after a loss is merged with the earlier map once place recognition
// finds it (relocalization off, so only the merge can bring the earlier map back): one
// trajectory file then holds the frames of both, in one frame and scale. (With the shipped
// vocabulary the second map, started at frame 139, finds the first at frame 359.)
TEST(RunCli, AMapStartedAfterALossIsMergedWithTheEarlierOne) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const fs::path config = tum_settings_with(dir / "settings.yaml", "DarkSLAM.tracking.relocalize: 0");
  const auto r = test::run_command(exe() + " run --dataset tum:" + tum() + " --config " + config.string() + " --out " +
                                   (dir / "out").string() +
                                   " --max-frames 420 --blackout 2:2 --no-mapping-thread --seed 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  ASSERT_GE(j["maps"].get<int>(), 2) << r.output;
  ASSERT_GE(j["map_merges"].get<int>(), 1) << r.output;
  const auto& merge = j["loop_closing"]["merges"][0];
  EXPECT_EQ(merge["map"].get<int>(), 0) << merge.dump();
  EXPECT_GT(merge["keyframes_moved"].get<int>(), 5) << merge.dump();
  const auto states = io::read_state_log(dir / "out" / "states.txt");
  std::map<int, size_t> ok_by_map;
  for (const auto& s : states) {
    if (s.state == io::TrackingState::Ok) ++ok_by_map[s.map_id];
  }
  ASSERT_GE(ok_by_map.size(), 2u) << r.output;
  // Every OK frame of the merged maps is in trajectory.txt (and the frames placed at their starts).
  const auto t = io::read_trajectory(dir / "out" / "trajectory.txt", io::TrajectoryFormat::Tum);
  EXPECT_EQ(expect_ok_and_placed_frames(t, states, {0, 1}), j["frames_before_initialization"].get<size_t>());
  EXPECT_EQ(t.size(), ok_by_map[0] + ok_by_map[1] + j["frames_before_initialization"].get<size_t>()) << r.output;
  EXPECT_TRUE(j["other_map_trajectories"].empty()) << j.dump();
  // And they agree with the ground truth in one Sim(3).
  const auto e = test::run_command(exe() + " eval --gt " + tum() + "/groundtruth.txt --est " +
                                   (dir / "out" / "trajectory.txt").string() + " --rot-from orientations --json " +
                                   (dir / "eval.json").string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const auto ev = nlohmann::json::parse(io::read_file(dir / "eval.json"));
  EXPECT_LT(ev["ate"]["rmse"].get<double>(), 0.05) << e.output;
}

// A camera looking ahead turns its last corner of the lap (frames ~680-720) at 2.6 deg per frame
// half a metre from a wall. Every frame becomes a keyframe, a few cm apart: with ORB-SLAM2's
// 1.15 deg minimum parallax for new points (DarkSLAM.mapping.minParallaxDeg: 1.146) nothing of
// the view coming in gets triangulated and tracking is lost at frame 701 (0 inliers; seed 3,
// measured); at the default 0.57 deg the turn is tracked through.
TEST(RunCli, FastTurnNearAWallKeepsTracking) {
  test::TempDir dir;
  const std::string seq = (dir / "forward").string();
  auto r = test::run_command(exe() + " render --scene room --trajectory rectangle --gaze forward --laps 1 --frames 800 "
                             "--preset bright --seed 3 --quiet --out " + seq);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(exe() + " run --dataset " + seq + " --no-mapping-thread --no-loop-closing --max-frames 720 "
                        "--seed 3 -q --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  EXPECT_EQ(j["maps"].get<int>(), 1) << r.output;
  const auto states = io::read_file(dir / "out" / "states.txt");
  EXPECT_EQ(states.find("LOST"), std::string::npos) << "tracking was lost in the turns";
  EXPECT_GE(j["frames_tracked"].get<int>(), 660) << "of 720, initialized by frame 60";
}

// A live source: GStreamer plays fr1_rpy's first 120 frames at the camera's 30 Hz (multifilesrc
// reads numbered names, so the test links them so) and `darkslam run` tracks them as they
// arrive. Timestamps are the arrival times; every frame delivered is either tracked or counted
// as dropped.
TEST(RunCli, TracksALiveGStreamerSource) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  fs::create_directories(dir / "frames");
  std::ifstream list(tum() + "/rgb.txt");
  std::string line;
  int n = 0;
  while (n < 120 && std::getline(list, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string t, rel;
    in >> t >> rel;
    fs::create_symlink(fs::path(tum()) / rel, dir / "frames" / fmt::format("{:06d}.png", n++));
  }
  const std::string pipeline = "multifilesrc location=" + (dir / "frames").string() +
                               "/%06d.png index=0 stop-index=119 caps=image/png,framerate=30/1 ! pngdec ! "
                               "videoconvert ! video/x-raw,format=GRAY8 ! appsink sync=true";
  const auto before = std::chrono::system_clock::now();
  const auto r = test::run_command(exe() + " run --dataset 'gst:" + pipeline + "' --config " + tum() +
                                   "/camera.yaml -q --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  EXPECT_TRUE(j["live"].get<bool>());
  EXPECT_FALSE(j["interrupted"].get<bool>());
  EXPECT_EQ(j["frames"].get<int>() + j["frames_dropped"].get<int>(), 120) << j.dump();
  // Measured: 101 of 120 tracked on a quiet machine, 57 of 113 taken with both cores busy
  // beside it (two `yes` processes).
  EXPECT_GE(j["frames_tracked"].get<int>(), 30) << "initialized in the first two seconds\n" << r.output;
  const auto trajectory = io::read_trajectory(dir / "out" / "trajectory.txt", io::TrajectoryFormat::Tum);
  ASSERT_FALSE(trajectory.empty());
  const int64_t before_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(before.time_since_epoch()).count();
  EXPECT_GT(trajectory.front().t_ns, before_ns) << "stamped at arrival";
  EXPECT_LT(trajectory.back().t_ns - trajectory.front().t_ns, int64_t{60} * 1'000'000'000);
}

// Ctrl-C ends a live run (an endless test source) with every output written and exit code 0.
TEST(RunCli, CtrlCEndsALiveRunWithEveryOutputWritten) {
  test::TempDir dir;
  test::write_file(dir / "camera.yaml", "%YAML:1.0\nCamera.fx: 300\nCamera.fy: 300\nCamera.cx: 159.5\n"
                                        "Camera.cy: 119.5\nCamera.width: 320\nCamera.height: 240\nCamera.fps: 30\n");
  test::write_file(dir / "run.sh",
                   exe() + " run --dataset 'gst:videotestsrc is-live=true pattern=ball ! "
                           "video/x-raw,width=320,height=240,framerate=30/1 ! videoconvert ! "
                           "video/x-raw,format=GRAY8 ! appsink' --config " + (dir / "camera.yaml").string() +
                       " -q --out " + (dir / "out").string() + " &\npid=$!\nsleep 3\nkill -INT $pid\nwait $pid\n");
  const auto r = test::run_command("sh " + (dir / "run.sh").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stopped by a signal (Ctrl-C)"), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  EXPECT_TRUE(j["interrupted"].get<bool>());
  EXPECT_GT(j["frames"].get<int>(), 10) << j.dump();
  for (const char* f : {"trajectory.txt", "states.txt", "diagnostics.txt", "keyframes.txt"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  }
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

TEST(RunCli, BadInputIsAClearError) {
  test::TempDir dir;
  auto r = test::run_command(exe() + " run --dataset /no/such/seq --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("dataset not found: /no/such/seq"), std::string::npos) << r.output;

  r = test::run_command(exe() + " run --dataset /no/such/seq");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;

  r = test::run_command(exe() + " run --dataset x --out y --frobnicate");
  EXPECT_EQ(r.exit_code, 2) << r.output;

  r = test::run_command(exe() + " run --dataset camera:97 --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot open camera 97 (V4L2)"), std::string::npos) << r.output;
  r = test::run_command(exe() + " run --dataset camera:0 --camera-size 640 --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--camera-size expects WxH"), std::string::npos) << r.output;

  if (test::shared_dir().empty()) GTEST_SKIP() << "../shared not found; skipping the cases that need a dataset";
  r = test::run_command(exe() + " run --dataset " + tum() + " --enhancer sepia --out " + (dir / "o").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("sepia"), std::string::npos) << r.output;

  test::write_file(dir / "bad.yaml", "%YAML:1.0\nCamera.fx: 500\nCamera.fy: 500\nCamera.cx: 320\nCamera.cy: 240\n"
                                     "Camera.width: 752\nCamera.height: 480\n");
  r = test::run_command(exe() + " run --dataset " + tum() + " --config " + (dir / "bad.yaml").string() + " --out " +
                        (dir / "o").string() + " -q");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("640x480"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o" / "trajectory.txt"));

  test::write_file(dir / "typo.yaml", "Camera.fx: 5OO\nCamera.fy: 500\nCamera.cx: 320\nCamera.cy: 240\n");
  r = test::run_command(exe() + " run --dataset " + tum() + " --config " + (dir / "typo.yaml").string() + " --out " +
                        (dir / "o").string() + " -q");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("typo.yaml:1: Camera.fx: expected a number, got '5OO'"), std::string::npos) << r.output;

  // A SLAM value out of range names the file, the line and the key that set it, and what the
  // key accepts (slam::SlamOptions::option_table()).
  for (const auto& [key, value, accepts] :
       {std::tuple{"DarkSLAM.mapping.minParallaxDeg", "-1", "a number in [0, 90)"},
        std::tuple{"DarkSLAM.tracking.relocalize", "2", "0 or 1"},
        std::tuple{"DarkSLAM.mapping.epipolarRatio", "1.5", "a number in (0, 1]"},
        std::tuple{"DarkSLAM.tracking.wideRadius", "-3", "a number in [0, 500]"},
        std::tuple{"DarkSLAM.init.matchLevels", "-1", "an integer in [0, 32]"},
        std::tuple{"DarkSLAM.ba.solver", "g2o", "ceres or schur"},
        std::tuple{"DarkSLAM.loopClosing.maxRotationShare", "-0.5", "a number >= 0"},
        std::tuple{"DarkSLAM.tracking.relocalizeSpeedFactor", "-1", "a number >= 0"},
        std::tuple{"DarkSLAM.tracking.relocalizeMinMatchShare", "1.5", "a number in [0, 1]"},
        std::tuple{"DarkSLAM.relocalization.minInliers", "3", "an integer >= 4"},
        std::tuple{"DarkSLAM.finalBundleAdjustment", "-5", "an integer >= 0"}}) {
    const std::string text = io::read_file(fs::path(tum()) / "camera.yaml") + "\n" + key + ": " + value + "\n";
    const auto line = std::count(text.begin(), text.end(), '\n');  // the last line
    test::write_file(dir / "value.yaml", text);
    r = test::run_command(exe() + " run --dataset " + tum() + " --config " + (dir / "value.yaml").string() +
                          " --out " + (dir / "o").string() + " -q");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    const std::string message =
        fmt::format("value.yaml:{}: {}: expected {}, got '{}'", line, key, accepts, value);
    EXPECT_NE(r.output.find(message), std::string::npos) << message << "\n" << r.output;
  }
}

// The lights go out for 2 s: tracking is lost, then relocalizes in the same map within 10
// frames (issue 7's relocalization criterion); with mapping inline, a seed gives the same run.
// The second run reads, enhances and extracts each frame while the previous one is tracked
// (--lookahead): the frame after the one that initialized was extracted ahead for
// initialization (twice the features) and is extracted again for tracking; the results must
// not change.
TEST(RunCli, RelocalizesAfterABlackoutInTheSameMapAndIsDeterministic) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  std::string traj[2], states_text[2];
  for (int i = 0; i < 2; ++i) {
    const fs::path out = dir / ("out" + std::to_string(i));
    const auto r = test::run_command(exe() + " run --dataset tum:" + tum() + " --config " + tum() +
                                     "/camera.yaml --out " + out.string() +
                                     " --max-frames 300 --blackout 6:2 --no-mapping-thread --seed 1 -q" +
                                     (i == 1 ? " --lookahead" : ""));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("blackout 6.00-8.00 s: tracking resumed"), std::string::npos) << r.output;
    const auto j = nlohmann::json::parse(io::read_file(out / "summary.json"));
    ASSERT_EQ(j["blackouts"].size(), 1u);
    const auto& b = j["blackouts"][0];
    EXPECT_GE(j["frames_blacked_out"].get<int>(), 55);
    ASSERT_FALSE(b["frames_to_resume"].is_null()) << b.dump();
    EXPECT_LE(b["frames_to_resume"].get<int>(), 10) << b.dump();
    EXPECT_TRUE(b["same_map"].get<bool>()) << b.dump();
    // Black frames are never tracked.
    const auto states = io::read_state_log(out / "states.txt");
    const int64_t t0 = states.front().t_ns;
    for (const auto& s : states) {
      const double t = static_cast<double>(s.t_ns - t0) * 1e-9;
      if (t >= 6.0 && t < 8.0) {
        EXPECT_NE(s.state, io::TrackingState::Ok) << t;
      }
    }
    traj[i] = io::read_file(out / "trajectory.txt");
    states_text[i] = io::read_file(out / "states.txt");
    EXPECT_EQ(j["lookahead"]["enabled"].get<bool>(), i == 1);
    if (i == 1) {
      EXPECT_GE(j["lookahead"]["frames_extracted_again"].get<int>(), 1) << "the frame after initialization";
    }
    EXPECT_GT(j["throughput_fps"].get<double>(), 0.0);
    EXPECT_TRUE(j["timing_ms"]["latency"]["median"].is_number());
  }
  EXPECT_EQ(traj[0], traj[1]) << "same seed, mapping inline, with and without the look-ahead: the same trajectory";
  EXPECT_EQ(states_text[0], states_text[1]);
}

TEST(RunCli, BadBlackoutIsAUsageError) {
  test::TempDir dir;
  for (const char* bad : {"8", "8:", "a:2", "8:0", "-1:2", "8:2x"}) {
    const auto r = test::run_command(exe() + " run --dataset x --out " + (dir / "o").string() + " --blackout " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("START:SECONDS"), std::string::npos) << bad << ": " << r.output;
  }
}

// The default front end: `auto` enhancement, the dataset's own camera.yaml read as settings
// (ORBextractor.* keys included), and diagnostics.txt with a row per frame saying what the
// front end measured and did. A darkened copy of the first frames of fr1_rpy (the benchmark's
// dark level, built by the test support) gets a gain; the well-lit original passes unchanged.
TEST(RunCli, DefaultFrontEndWritesPerFrameDiagnostics) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  // A TUM copy of fr1_rpy's first 60 frames with a camera.yaml that sets the feature count.
  const fs::path seq = dir / "seq";
  fs::create_directories(seq / "rgb");
  std::ifstream list(tum() + "/rgb.txt");
  std::string line, rgb;
  int n = 0;
  while (std::getline(list, line) && n < 60) {
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.find(' ');
    fs::copy_file(fs::path(tum()) / line.substr(space + 1), seq / line.substr(space + 1));
    rgb += line + "\n";
    ++n;
  }
  test::write_file(seq / "rgb.txt", rgb);
  std::string camera = io::read_file(fs::path(tum()) / "camera.yaml");
  test::write_file(seq / "camera.yaml", camera + "ORBextractor.nFeatures: 1234\n");
  auto r = test::run_command(exe() + " run --dataset " + seq.string() + " --out " + (dir / "out").string() +
                             " --no-mapping-thread --seed 1 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ORBextractor: nFeatures 1234,"), std::string::npos) << "camera.yaml read as settings:\n"
                                                                            << r.output;
  EXPECT_NE(r.output.find("noiseAware 1"), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  EXPECT_EQ(j["enhancer"].get<std::string>().rfind("auto:", 0), 0u) << j["enhancer"];

  const std::string diag = io::read_file(dir / "out" / "diagnostics.txt");
  std::istringstream in(diag);
  std::getline(in, line);
  EXPECT_EQ(line, "# timestamp state exposure_dn noise_dn gain gamma keypoints inliers");
  const auto states = io::read_state_log(dir / "out" / "states.txt");
  size_t rows = 0, ok_with_inliers = 0;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    double t = 0, exposure = 0, noise = 0, gain = 0, gamma = 0;
    std::string state;
    int keypoints = 0, inliers = 0;
    ASSERT_TRUE(f >> t >> state >> exposure >> noise >> gain >> gamma >> keypoints >> inliers) << line;
    ASSERT_LT(rows, states.size());
    EXPECT_EQ(state, io::to_string(states[rows].state));
    EXPECT_GT(exposure, 60.0) << line;  // well lit
    EXPECT_GT(noise, 0.0) << line;
    EXPECT_EQ(gain, 1.0) << line;
    EXPECT_GT(keypoints, 1000) << line;
    ok_with_inliers += state == "OK" && inliers >= 30;
    ++rows;
  }
  EXPECT_EQ(rows, 60u);
  EXPECT_GT(ok_with_inliers, 30u);

  // The benchmark's dark level: the same diagnostics show the gain that auto applied.
  const fs::path dark = test::dark_benchmark_dir() / "fr1_rpy_dark";
  r = test::run_command(exe() + " run --dataset " + dark.string() + " --config " + tum() + "/camera.yaml --out " +
                        (dir / "dark").string() + " --max-frames 30 --no-mapping-thread -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream d(io::read_file(dir / "dark" / "diagnostics.txt"));
  std::getline(d, line);
  std::getline(d, line);
  std::istringstream f(line);
  double t = 0, exposure = 0, noise = 0, gain = 0;
  std::string state;
  ASSERT_TRUE(f >> t >> state >> exposure >> noise >> gain) << line;
  EXPECT_LT(exposure, 20.0) << line;
  EXPECT_GT(gain, 3.0) << line;
}

// The start-up log names the values in use, those set in the settings file included.
TEST(RunCli, StartUpLogShowsTheValuesInUse) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const auto settings = tum_settings_with(dir / "s.yaml",
                                          "DarkSLAM.init.ransacIterations: 123\nDarkSLAM.init.minKeypoints: 77\n"
                                          "DarkSLAM.tracking.lostSecondsBeforeNewMap: 0.75\n"
                                          "DarkSLAM.tracking.relocalize: 0\nDarkSLAM.vocabulary: none");
  const auto r = test::run_command(exe() + " run --dataset tum:" + tum() + " --config " + settings.string() +
                                   " --max-frames 2 -q --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* s : {"] info DarkSLAM.init: featuresFactor 2, minKeypoints 77,", "ransacIterations 123,",
                        "minInliersMotion 10,", "lostSecondsBeforeNewMap 0.75, relocalize 0,", "vocabulary none,",
                        "DarkSLAM.ba: solver schur", "command line: seed 0, mapping threaded"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
  }
  const auto bound = tum_settings_with(dir / "b.yaml",
                                       "DarkSLAM.tracking.relocalizeSpeedFactor: 2.5\n"
                                       "DarkSLAM.tracking.relocalizeMinMatchShare: 0.4\nDarkSLAM.vocabulary: none");
  const auto rb = test::run_command(exe() + " run --dataset tum:" + tum() + " --config " + bound.string() +
                                    " --max-frames 2 -q --out " + (dir / "out2").string());
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  for (const char* s : {"relocalizeSpeedFactor 2.5, relocalizeMinMatchShare 0.4"}) {
    EXPECT_NE(rb.output.find(s), std::string::npos) << s << "\n" << rb.output;
  }
}
