// Relocalization that a repeated pattern does not fool (slam/motion_bound.h and the local-map
// confirmation in slam/tracking.h), end to end on the rendered room: its calibration charts
// share their layout across walls, and a lost forward camera used to relocalize at the chart on
// the opposite wall.
#include <gtest/gtest.h>

#include <cstdio>

#include <nlohmann/json.hpp>

#include "eval/evaluate.h"
#include "io/dataset.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "support/test_support.h"

using namespace darkslam;

// One lap of the room at 1 lx with the camera looking where it goes, a 1.5 s blackout in the
// third corner's turn, everything inline (deterministic). The camera comes back facing a wall
// the map has not seen; the map's keyframes 3.3 m away on the other side of the room see a chart
// of the same layout. Measured (render seed 2873, run seed 1): without the checks the tracker
// relocalized there with 63 PnP inliers (11% of the local map's points in view matched, against
// 54% while tracking) and the trajectory's ATE was 0.72 m; with them those relocalizations are
// refused, the frames after the blackout go to a new map or back to the right place, and the
// ATE of what is tracked is below 2 cm.
TEST(Relocalization, ARepeatedChartAfterABlackoutIsNotTakenForThePlace) {
  test::TempDir dir;
  const std::string seq = (dir / "forward").string();
  const std::string exe = test::darkslam_exe().string();
  auto r = test::run_command(exe + " render --scene room --trajectory rectangle --gaze forward --laps 2 --frames 800 "
                             "--preset dark --seed 2873 --quiet --out " + seq);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string out = (dir / "out").string();
  // The scenario pins the FAST fallback's noise floor in every cell (before 2026-12-25): with
  // darkslam run's default the tracker no longer meets the twin chart (measured: ATE 2.6 cm,
  // no refusal to check).
  const std::string config = (dir / "settings.yaml").string();
  test::write_file(config, io::read_file(std::filesystem::path(seq) / "camera.yaml") +
                               "\nORBextractor.noiseFlatCellSigmas: 0\n");
  r = test::run_command(exe + " run --dataset " + seq + " --config " + config +
                        " --no-mapping-thread --seed 1 -q -v --max-frames 420 --blackout 13:1.5 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto gt = io::open_dataset(seq)->ground_truth();
  ASSERT_TRUE(gt.has_value());
  eval::EvalOptions eo;
  eo.frames = eval::dataset_frame_span(seq);
  const auto e = eval::evaluate(io::read_trajectory(dir / "out" / "trajectory.txt", io::TrajectoryFormat::Tum), *gt, eo);
  std::printf("forward room, blackout at 13 s: %zu frames in trajectory.txt, ATE RMSE %.4f m\n", e.matched,
              e.ate_m.rmse);
  EXPECT_LT(e.ate_m.rmse, 0.05) << r.output;
  EXPECT_GE(e.matched, 250u) << r.output;
  // The refusals are said, with their reason.
  EXPECT_NE(r.output.find("not confirmed by the local map"), std::string::npos) << r.output;
}
