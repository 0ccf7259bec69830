#include <gtest/gtest.h>

#include <random>

#include "common/error.h"
#include "io/state_log.h"
#include "io/trajectory.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::io;

namespace {

Trajectory random_trajectory(size_t n, int64_t t0_ns, int64_t dt_ns) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  Trajectory t;
  for (size_t i = 0; i < n; ++i) {
    Quat q(g(rng), g(rng), g(rng), g(rng));
    t.push_back({t0_ns + static_cast<int64_t>(i) * dt_ns, SE3(q.normalized(), Vec3(g(rng), g(rng), g(rng)))});
  }
  return t;
}

void expect_same(const Trajectory& a, const Trajectory& b, bool same_times = true) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    if (same_times) {
      EXPECT_EQ(a[i].t_ns, b[i].t_ns) << i;
    }
    EXPECT_LT((a[i].T_w_c.translation() - b[i].T_w_c.translation()).norm(), 1e-7) << i;
    EXPECT_LT((a[i].T_w_c.rotation() - b[i].T_w_c.rotation()).norm(), 1e-7) << i;
  }
}

}  // namespace

class TrajectoryRoundTrip : public ::testing::TestWithParam<TrajectoryFormat> {};

TEST_P(TrajectoryRoundTrip, WriteThenRead) {
  test::TempDir dir;
  const Trajectory t = random_trajectory(25, 1305031229528748000LL, 33333333);
  const auto file = dir / (GetParam() == TrajectoryFormat::Euroc ? "t.csv" : "t.txt");
  write_trajectory(file, t, GetParam());
  std::vector<int64_t> times;
  for (const auto& p : t) times.push_back(p.t_ns);
  const Trajectory back = read_trajectory(file, GetParam(), &times);
  expect_same(t, back);
  EXPECT_EQ(detect_trajectory_format(file), GetParam());
}

INSTANTIATE_TEST_SUITE_P(Formats, TrajectoryRoundTrip,
                         ::testing::Values(TrajectoryFormat::Tum, TrajectoryFormat::Kitti, TrajectoryFormat::Euroc),
                         [](const auto& param_info) { return to_string(param_info.param); });

TEST(Trajectory, KittiWithoutTimesUsesIndexSeconds) {
  test::TempDir dir;
  write_trajectory(dir / "k.txt", random_trajectory(3, 0, 1), TrajectoryFormat::Kitti);
  const Trajectory back = read_trajectory(dir / "k.txt", TrajectoryFormat::Kitti);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].t_ns, 2'000'000'000);
}

TEST(Trajectory, MalformedLinesNameFileAndLine) {
  test::TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n", ":2: expected 8 fields"},
      {"1.0 0 0 0 0 0 0 1\n2.0 0 0 x 0 0 0 1\n", ":2: expected a number for tz, got 'x'"},
      {"1.0 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n", ":2: timestamp 0.500000 does not increase"},
      {"# c\n1.0 0 0 0 0 0 0 0\n", ":2: quaternion has zero norm"},
      {"1.0 0 0 0 0 0 0 2\n", ":1: quaternion is not unit length"},
  };
  for (const auto& [text, expected] : cases) {
    test::write_file(dir / "bad.txt", text);
    try {
      read_trajectory(dir / "bad.txt", TrajectoryFormat::Tum);
      ADD_FAILURE() << "no error for " << text;
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.txt" + expected), std::string::npos) << e.what();
    }
  }
  test::write_file(dir / "bad_kitti.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n2 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_THROW(read_trajectory(dir / "bad_kitti.txt", TrajectoryFormat::Kitti), ParseError);
  test::write_file(dir / "seven.txt", "1 2 3 4 5 6 7\n");
  EXPECT_THROW(detect_trajectory_format(dir / "seven.txt"), ParseError);
  EXPECT_THROW(parse_trajectory_format("bag"), Error);
}

TEST(Trajectory, NearestPose) {
  const Trajectory t = random_trajectory(5, 1'000'000'000, 100'000'000);  // 1.0, 1.1, ... 1.4 s
  EXPECT_EQ(nearest_pose(t, 1'110'000'000, 20'000'000).value(), 1u);
  EXPECT_EQ(nearest_pose(t, 1'160'000'000, 50'000'000).value(), 2u);
  EXPECT_FALSE(nearest_pose(t, 1'150'000'000, 20'000'000).has_value());
  EXPECT_FALSE(nearest_pose(t, 2'000'000'000, 20'000'000).has_value());
  EXPECT_EQ(nearest_pose(t, 0, 2'000'000'000).value(), 0u);
}

TEST(StateLog, RoundTripAndBadState) {
  test::TempDir dir;
  std::vector<FrameStateRecord> r = {{1'000'000'000, TrackingState::NotInitialized, -1},
                                     {1'033'333'333, TrackingState::Ok, 0},
                                     {1'066'666'666, TrackingState::Lost, 0},
                                     {1'100'000'000, TrackingState::Ok, 1}};
  write_state_log(dir / "states.txt", r);
  const auto back = read_state_log(dir / "states.txt");
  ASSERT_EQ(back.size(), r.size());
  for (size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(back[i].t_ns, r[i].t_ns);
    EXPECT_EQ(back[i].state, r[i].state);
    EXPECT_EQ(back[i].map_id, r[i].map_id);
  }
  test::write_file(dir / "bad.txt", "1.0 OK 0\n2.0 TRACKING 0\n");
  try {
    read_state_log(dir / "bad.txt");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:2: unknown tracking state 'TRACKING'"), std::string::npos)
        << e.what();
  }
}

TEST(Trajectory, NanPosesSkippedOnlyWhenAsked) {
  test::TempDir dir;
  test::write_file(dir / "t.txt",
                   "1.0 0 0 0 0 0 0 1\n"
                   "2.0 nan nan nan nan nan nan nan\n"
                   "3.0 1 2 3 0 0 0 1\n");
  EXPECT_THROW(read_trajectory(dir / "t.txt", TrajectoryFormat::Tum), ParseError);
  TrajectoryReadOptions options;
  options.skip_nan_poses = true;
  TrajectoryReadInfo info;
  const Trajectory t = read_trajectory(dir / "t.txt", TrajectoryFormat::Tum, options, &info);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(info.nan_poses_skipped, 1u);
  EXPECT_EQ(t[1].t_ns, 3'000'000'000);
  EXPECT_DOUBLE_EQ(t[1].T_w_c.translation().z(), 3.0);
}

TEST(Trajectory, SkippedKittiNanLineUsesUpItsTimestamp) {
  test::TempDir dir;
  test::write_file(dir / "k.txt",
                   "1 0 0 0 0 1 0 0 0 0 1 0\n"
                   "NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN NaN\n"
                   "1 0 0 5 0 1 0 0 0 0 1 0\n");
  const std::vector<int64_t> times = {10, 20, 30};
  TrajectoryReadOptions options;
  options.kitti_times_ns = &times;
  options.skip_nan_poses = true;
  const Trajectory t = read_trajectory(dir / "k.txt", TrajectoryFormat::Kitti, options);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].t_ns, 30);
  EXPECT_DOUBLE_EQ(t[1].T_w_c.translation().x(), 5.0);
}

TEST(Trajectory, EqualTimestampsOnlyWhenAllowed) {
  test::TempDir dir;
  test::write_file(dir / "t.txt",
                   "1.0 0 0 0 0 0 0 1\n"
                   "1.0 1 0 0 0 0 0 1\n"
                   "2.0 2 0 0 0 0 0 1\n");
  EXPECT_THROW(read_trajectory(dir / "t.txt", TrajectoryFormat::Tum), ParseError);
  TrajectoryReadOptions options;
  options.allow_equal_timestamps = true;
  EXPECT_EQ(read_trajectory(dir / "t.txt", TrajectoryFormat::Tum, options).size(), 3u);
  test::write_file(dir / "d.txt", "2.0 0 0 0 0 0 0 1\n1.0 1 0 0 0 0 0 1\n");
  EXPECT_THROW(read_trajectory(dir / "d.txt", TrajectoryFormat::Tum, options), ParseError);
}
