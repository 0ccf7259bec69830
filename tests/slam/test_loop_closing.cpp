// Loop closing: the pieces it relies on (poses kept relative to keyframes, pausing local
// mapping) and the whole thing on rendered two-lap sequences of the room, with everything
// inline so that the runs are deterministic.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <future>

#include <nlohmann/json.hpp>

#include "eval/evaluate.h"
#include "io/dataset.h"
#include "io/settings.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "map/map.h"
#include "sim/render_dataset.h"
#include "slam/essential_graph.h"
#include "slam/reference_pose.h"
#include "slam/system.h"
#include "support/test_support.h"

using namespace darkslam;

namespace {

std::shared_ptr<const feature::FrameFeatures> features(size_t n) {
  std::vector<cv::KeyPoint> kps;
  for (size_t i = 0; i < n; ++i) kps.emplace_back(cv::Point2f(10.f + static_cast<float>(i), 20.f), 31.f, 0.f, 1.f, 0);
  return std::make_shared<feature::FrameFeatures>(feature::FrameFeatures::build_undistorted(
      kps, cv::Mat::zeros(static_cast<int>(n), 32, CV_8U), feature::ScaleLevels(8, 1.2), {0, 640, 0, 480}));
}

SE3 pose(double yaw, const Vec3& t) { return SE3(Eigen::AngleAxisd(yaw, Vec3::UnitY()).toRotationMatrix(), t); }

double distance(const SE3& a, const SE3& b) {
  return (a.translation() - b.translation()).norm() + (a.quat().angularDistance(b.quat()));
}

// Three keyframes in `m`, each the spanning-tree parent of the next.
std::array<map::KeyFramePtr, 3> chain_of_three(map::Map& m) {
  std::array<map::KeyFramePtr, 3> kfs{
      std::make_shared<map::KeyFrame>(0, 0, 0, features(4), pose(0, Vec3::Zero())),
      std::make_shared<map::KeyFrame>(1, 5, 5, features(4), pose(0.1, Vec3(-0.2, 0, 0))),
      std::make_shared<map::KeyFrame>(2, 9, 9, features(4), pose(0.2, Vec3(-0.4, 0, 0.1)))};
  kfs[1]->set_parent(kfs[0].get());
  kfs[2]->set_parent(kfs[1].get());
  for (const auto& kf : kfs) m.add_keyframe(kf);
  return kfs;
}

}  // namespace

TEST(ReferencePose, FollowsItsKeyframeAndItsParentOnceCulled) {
  map::Map m(0);
  auto [kf0, kf1, kf2] = chain_of_three(m);
  const map::MapLock lock(m);
  const SE3 T_c_w = pose(0.15, Vec3(-0.3, 0.05, 0));
  const SE3 T_c_r = T_c_w * kf1->T_c_w().inverse();
  EXPECT_LT(distance(slam::pose_from_reference(lock, m, *kf1, T_c_r), T_c_w), 1e-12);

  // A correction moves kf1: the frame moves with it.
  const SE3 correction = pose(0.05, Vec3(0.1, 0, 0));
  kf1->set_pose(kf1->T_c_w() * correction);
  EXPECT_LT(distance(slam::pose_from_reference(lock, m, *kf1, T_c_r), T_c_w * correction), 1e-12);

  // kf1 is culled, then kf0 moves: the frame follows kf0 through kf1's pose relative to it.
  const SE3 T_c_w_now = slam::pose_from_reference(lock, m, *kf1, T_c_r);
  kf1->set_bad();
  m.erase_keyframe(kf1.get());
  ASSERT_TRUE(kf1->bad());
  EXPECT_EQ(kf2->parent(), kf0.get()) << "the child joins the grandparent";
  const SE3 move0 = pose(-0.1, Vec3(0, 0.2, 0));
  kf0->set_pose(kf0->T_c_w() * move0);
  EXPECT_LT(distance(slam::pose_from_reference(lock, m, *kf1, T_c_r), T_c_w_now * move0), 1e-12);
  // ... also once kf1 itself is freed: the map's table has what the climb needs.
  kf1.reset();
  const auto T = m.pose_from(lock, 1, T_c_r);
  ASSERT_TRUE(T.has_value());
  EXPECT_LT(distance(*T, T_c_w_now * move0), 1e-12);
}

// The essential graph in snapshot -> solve -> merge (slam/essential_graph.h): the solve moves the
// loop's keyframe, and a keyframe that entered the map after the snapshot follows its
// spanning-tree parent, its point with it.
TEST(EssentialGraph, AKeyframeAddedAfterTheSnapshotFollowsItsParent) {
  map::Map m(0);
  auto [kf0, kf1, kf2] = chain_of_three(m);
  // A loop says kf2 is elsewhere.
  const SE3 kf2_before = kf2->T_c_w();
  slam::EssentialGraphInput in;
  in.current = kf2.get();
  in.loop = kf0.get();
  in.uncorrected_S_c_w[kf2.get()] = Sim3(kf2_before);
  in.corrected_S_c_w[kf2.get()] = Sim3(kf2_before * pose(0.05, Vec3(0.1, 0, 0)));
  in.loop_connections[kf2.get()].insert(kf0.get());
  slam::EssentialGraphProblem graph;
  {
    const map::MapLock lock(m);
    graph = slam::essential_graph_snapshot(lock, m, in);
  }
  EXPECT_EQ(graph.stats.nodes, 3u);
  EXPECT_EQ(graph.stats.edges, 3u) << "the loop link and two spanning-tree edges";

  // Meanwhile kf3 enters as kf2's child, with a point of its own.
  auto kf3 = std::make_shared<map::KeyFrame>(3, 12, 12, features(4), pose(0.25, Vec3(-0.5, 0, 0.1)));
  kf3->set_parent(kf2.get());
  auto p = std::make_shared<map::MapPoint>(0, kf3->T_w_c() * Vec3(0.1, 0, 2), 3);
  p->add_observation(kf3.get(), 0);
  kf3->set_point(0, p);
  p->update_normal_and_depth();
  m.add_keyframe(kf3);
  m.add_point(p);
  const SE3 T_3_2 = kf3->T_c_w() * kf2->T_c_w().inverse();
  const Vec3 p_c3 = kf3->T_c_w() * p->position();

  slam::essential_graph_solve(graph);
  {
    const map::MapLock lock(m);
    slam::essential_graph_merge(lock, m, graph);
  }
  EXPECT_EQ(graph.stats.keyframes_propagated, 1u);
  EXPECT_GT(distance(kf2->T_c_w(), kf2_before), 1e-3) << "the loop moved kf2";
  EXPECT_LT(distance(kf0->T_c_w(), pose(0, Vec3::Zero())), 1e-12) << "the origin is fixed";
  EXPECT_LT(distance(kf3->T_c_w(), T_3_2 * kf2->T_c_w()), 1e-9) << "kf3 keeps its pose relative to kf2";
  EXPECT_LT((kf3->T_c_w() * p->position() - p_c3).norm(), 1e-9) << "its point moves with it";
}

TEST(LocalMapping, PauseIsAcknowledgedAndStopsKeyframeIntake) {
  slam::SlamOptions options;
  options.local_mapping_thread = true;
  geometry::PinholeCamera camera;
  slam::LocalMapping mapping(options, camera);
  mapping.start();
  EXPECT_TRUE(mapping.accepts_keyframes());
  mapping.pause();
  EXPECT_FALSE(mapping.accepts_keyframes()) << "no keyframes while loop closing corrects the map";
  mapping.pause();  // a second pauser (global BA) nests
  mapping.resume();
  EXPECT_FALSE(mapping.accepts_keyframes());
  mapping.resume();
  EXPECT_TRUE(mapping.accepts_keyframes());
  mapping.stop();
  mapping.pause();  // no thread: returns at once
  mapping.resume();
}

namespace {

// Frames per lap: 10 m of path at 20 Hz (ORB-SLAM2 tracks it; small enough for CI).
constexpr int kLapFrames = 120;

struct LapRun {
  io::Trajectory trajectory;
  io::Trajectory recomposed;  // the same frames without the final refinement
  slam::LoopStats loops;
  slam::MappingStats mapping;
  size_t frames = 0;
  size_t tracked = 0;
  size_t placed = 0;  // reference and ROTATION_ONLY frames placed at initialization
};

LapRun run_slam(const std::filesystem::path& root, bool loop_closing) {
  auto dataset = io::open_dataset(root.string());
  const geometry::PinholeCamera camera(*dataset->camera());
  slam::SlamOptions options = slam::SlamOptions::from(io::Settings::load(root / "camera.yaml"));
  options.local_mapping_thread = false;  // deterministic
  options.loop_closing = loop_closing;
  options.vocabulary = (test::source_dir() / "data" / "vocab" / "darkslam_k10_L5.dsv").string();
  slam::System system(camera, options);
  LapRun r;
  while (auto f = dataset->next()) {
    const auto out = system.process(f->image, f->t_ns, f->index);
    ++r.frames;
    r.tracked += out.T_w_c.has_value();
  }
  system.finish();
  r.trajectory = system.frame_trajectory();
  r.placed = system.frames_placed_before_initialization();
  r.recomposed = system.frame_trajectory(std::nullopt, false);
  r.loops = system.loop_stats();
  r.mapping = system.mapping_stats();
  return r;
}

}  // namespace

TEST(LoopClosing, TwoLapRoomClosesTheLoopAndReducesTheError) {
  test::TempDir dir;
  sim::RenderOptions ro;
  ro.laps = 2;
  ro.frames = kLapFrames * 2;
  ro.lux = sim::lux_preset("bright");
  ro.seed = 1;
  ro.progress = false;
  sim::render_dataset(dir / "room", ro);
  const auto root = dir / "room";
  auto gt = io::open_dataset(root.string())->ground_truth();
  ASSERT_TRUE(gt.has_value());

  const LapRun with = run_slam(root, true);
  const LapRun without = run_slam(root, false);
  ASSERT_FALSE(with.loops.loops.empty()) << "no loop closed";
  const auto& loop = with.loops.loops.front();
  // Detected when the second lap comes back to where the first one started.
  EXPECT_GE(loop.frame_index, static_cast<size_t>(kLapFrames * 9 / 10));
  EXPECT_LT(loop.loop_frame_index, static_cast<size_t>(kLapFrames / 4));
  EXPECT_GE(loop.sim3_inliers, 20);
  EXPECT_GE(loop.matches, 40);
  EXPECT_EQ(with.loops.correct_ms.size(), with.loops.loops.size());
  EXPECT_GE(with.loops.global_ba_completed, 1);
  EXPECT_TRUE(without.loops.loops.empty());
  // Inline, nothing can interrupt local mapping: every keyframe but the first two (the map has
  // fewer than three) gets its local bundle adjustment, also after the correction paused it.
  EXPECT_GE(with.mapping.local_ba_ms.size() + 2, static_cast<size_t>(with.mapping.keyframes_processed));
  // One pose per tracked frame (and the reference frame), recomposed after the corrections.
  EXPECT_GE(with.placed, 1u);
  EXPECT_EQ(with.trajectory.size(), with.tracked + with.placed);
  EXPECT_GT(with.tracked, with.frames * 9 / 10);

  eval::EvalOptions eo;
  eo.frames = eval::dataset_frame_span(root.string());
  const double ate_with = eval::evaluate(with.trajectory, *gt, eo).ate_m.rmse;
  const double ate_without = eval::evaluate(without.trajectory, *gt, eo).ate_m.rmse;
  std::printf("loop at frame %zu with frame %zu; ATE RMSE %.4f m with loop closing, %.4f m without\n",
              loop.frame_index, loop.loop_frame_index, ate_with, ate_without);
  // The loop removes the drift there is: with the shipped vocabulary (trained on other images)
  // 2.2 mm against 2.4 mm without; the earlier fr1_rpy-trained one drifted more without the loop
  // (2.1 mm against 3.8 mm). Either way the two laps end within a few millimetres.
  EXPECT_LT(ate_with, ate_without) << "ATE RMSE with loop closing " << ate_with << " m, without " << ate_without
                                   << " m";
  EXPECT_LT(ate_with, 0.004) << "ATE RMSE with loop closing " << ate_with << " m";
  // Refining every frame against the final map beats keeping its pose relative to its keyframe.
  ASSERT_EQ(with.recomposed.size(), with.trajectory.size());
  const double ate_recomposed = eval::evaluate(with.recomposed, *gt, eo).ate_m.rmse;
  std::printf("frames recomposed from keyframes without refinement: ATE RMSE %.4f m\n", ate_recomposed);
  EXPECT_LT(ate_with, ate_recomposed);
}

// Issue 7's acceptance on the rendered two-lap rectangle with the camera looking where it goes
// (a robot's camera): 2 laps in 1600 frames, bright, the runs inline (deterministic), with and
// without loop closing. Without, monocular scale drift leaves 77 mm of ATE (seed 1, measured);
// with, the loop is closed where the camera sees again the wall the run initialized on (frame
// ~720 of lap one's 800) and the error is about a twelfth of that (6.4 mm). The two runs go side
// by side: about 2 minutes on the 2-core machine.
TEST(LoopClosing, ForwardRectangleLoopRemovesMostOfTheDrift) {
  test::TempDir dir;
  const std::string seq = (dir / "forward").string();
  const std::string exe = test::darkslam_exe().string();
  auto r = test::run_command(exe + " render --scene room --trajectory rectangle --gaze forward --laps 2 --frames 1600 "
                             "--preset bright --seed 1 --quiet --out " + seq);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto run = [&](const std::string& out, const std::string& flags) {
    const std::string command = exe + " run --dataset " + seq + " --no-mapping-thread --seed 1 -q " + flags +
                                " --out " + (dir / out).string();
    return std::async(std::launch::async, [command] { return test::run_command(command); });
  };
  auto with_future = run("lc", "");
  auto without_future = run("open", "--no-loop-closing");
  const auto with_run = with_future.get();
  const auto without_run = without_future.get();
  ASSERT_EQ(with_run.exit_code, 0) << with_run.output;
  ASSERT_EQ(without_run.exit_code, 0) << without_run.output;

  const auto j = nlohmann::json::parse(io::read_file(dir / "lc" / "summary.json"));
  EXPECT_EQ(j["maps"].get<int>(), 1);
  EXPECT_GE(j["tracked_fraction"].get<double>(), 0.95);
  ASSERT_GE(j["loop_closures"].get<int>(), 1) << with_run.output;
  const auto& loop = j["loop_closing"]["loops"][0];
  EXPECT_GE(loop["frame"].get<int>(), 600) << "the loop closes where the view of the start comes back";
  EXPECT_LT(loop["loop_frame"].get<int>(), 100);

  auto gt = io::open_dataset(seq)->ground_truth();
  ASSERT_TRUE(gt.has_value());
  eval::EvalOptions eo;
  eo.frames = eval::dataset_frame_span(seq);
  auto ate = [&](const std::string& out) {
    return eval::evaluate(io::read_trajectory(dir / out / "trajectory.txt", io::TrajectoryFormat::Tum), *gt, eo)
        .ate_m.rmse;
  };
  const double ate_with = ate("lc"), ate_without = ate("open");
  std::printf("forward rectangle, loop at frame %d with frame %d: ATE RMSE %.4f m with loop closing, %.4f m without "
              "(ratio %.3f)\n",
              loop["frame"].get<int>(), loop["loop_frame"].get<int>(), ate_with, ate_without, ate_with / ate_without);
  EXPECT_LE(ate_with, 0.2 * ate_without) << "ATE RMSE with loop closing " << ate_with << " m, without " << ate_without
                                         << " m";
}

// The room has look-alike charts on different walls. Looking ahead along the rectangle (render
// seed 4656), keyframe 79 (frame 241) finds the chart it sees on the west wall in keyframe 44
// (frame 131), which saw its twin on the north wall 5.5 s earlier: 72 Sim(3) inliers and 142
// matches pass ORB-SLAM2's checks, and closing that loop turns the map 100 deg where the camera
// turned 129 deg in between. The map breaks and tracking is lost (measured: a second map). A
// loop whose rotation correction exceeds half the turn since the loop keyframe (+ 20 deg) is
// refused (DarkSLAM.loopClosing.maxRotationShare), and the run goes on in one map.
TEST(LoopClosing, ALookAlikePlaceThatWouldUndoTheTurnIsRefused) {
  test::TempDir dir;
  const std::string seq = (dir / "forward").string();
  const std::string exe = test::darkslam_exe().string();
  auto r = test::run_command(exe + " render --scene room --trajectory rectangle --gaze forward --laps 1 --frames 400 "
                             "--preset bright --seed 4656 --quiet --out " + seq);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The map that meets the look-alike: new points matched over every pair of keypoints. With
  // triangulation by words (the default since 2026-12-25) this run's map never proposes that
  // loop, so the scenario pins the pairwise search; and, since the same day, the FAST fallback's
  // noise floor in every cell (with darkslam run's default the map does not meet it either).
  const std::string settings = io::read_file(std::filesystem::path(seq) / "camera.yaml") +
                               "\nDarkSLAM.mapping.epipolarByWords: 0\nORBextractor.noiseFlatCellSigmas: 0\n";
  test::write_file(dir / "check.yaml", settings);
  test::write_file(dir / "no_check.yaml", settings + "DarkSLAM.loopClosing.maxRotationShare: 0\n");
  auto run = [&](const std::string& out, const std::string& flags) {
    const std::string command = exe + " run --dataset " + seq + " --no-mapping-thread --seed 1 -q --max-frames 260 " +
                                flags + " --out " + (dir / out).string();
    return std::async(std::launch::async, [command] { return test::run_command(command); });
  };
  auto checked_future = run("checked", "--config " + (dir / "check.yaml").string());
  auto unchecked_future = run("unchecked", "--config " + (dir / "no_check.yaml").string());
  const auto checked = checked_future.get(), unchecked = unchecked_future.get();
  ASSERT_EQ(checked.exit_code, 0) << checked.output;
  ASSERT_EQ(unchecked.exit_code, 0) << unchecked.output;

  const auto j = nlohmann::json::parse(io::read_file(dir / "checked" / "summary.json"));
  ASSERT_GE(j["loop_closing"]["refused"].size(), 1u) << j["loop_closing"].dump();
  const auto& refused = j["loop_closing"]["refused"][0];
  EXPECT_GT(refused["rotation_deg"].get<double>(), 0.5 * (refused["turned_deg"].get<double>() + 20.0));
  EXPECT_EQ(j["loop_closures"].get<int>(), 0) << j["loop_closing"].dump();
  EXPECT_EQ(j["maps"].get<int>(), 1);
  EXPECT_GE(j["frames_tracked"].get<int>(), 250) << "of 260";

  const auto u = nlohmann::json::parse(io::read_file(dir / "unchecked" / "summary.json"));
  EXPECT_GE(u["loop_closures"].get<int>(), 1) << "without the check the look-alike closes a loop";
  EXPECT_TRUE(u["loop_closing"]["refused"].empty());
  EXPECT_GE(u["maps"].get<int>(), 2) << "and the broken map loses tracking";
}
