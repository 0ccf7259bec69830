// MotionBound: a relocalized pose must be reachable from the last tracked one at the speeds the
// camera was seen moving (slam/motion_bound.h).
#include <gtest/gtest.h>

#include "map/keyframe.h"
#include "map/map.h"
#include "map/map_point.h"
#include "slam/motion_bound.h"

using namespace darkslam;

namespace {

constexpr int64_t kFrameNs = 50'000'000;  // 20 Hz

map::KeyFramePtr keyframe(const SE3& T_c_w, double point_depth = 0) {
  std::vector<cv::KeyPoint> kps{cv::KeyPoint(cv::Point2f(320, 240), 31.f, 0.f, 1.f, 0)};
  auto f = std::make_shared<feature::FrameFeatures>(feature::FrameFeatures::build_undistorted(
      kps, cv::Mat::zeros(1, 32, CV_8U), feature::ScaleLevels(8, 1.2), {0, 640, 0, 480}));
  auto kf = std::make_shared<map::KeyFrame>(0, 0, 0, f, T_c_w);
  if (point_depth > 0) {
    // One point straight ahead: the keyframe's median depth.
    auto p = std::make_shared<map::MapPoint>(0, T_c_w.inverse() * Vec3(0, 0, point_depth), 0);
    kf->set_point(0, p);
  }
  return kf;
}

// A camera at `centre` looking along +z turned by `yaw` about y (T_c_w).
SE3 camera_at(const Vec3& centre, double yaw = 0) {
  const Mat33 R_w_c = Eigen::AngleAxisd(yaw, Vec3::UnitY()).toRotationMatrix();
  return SE3(R_w_c, centre).inverse();
}

// 30 frames moving along x at 1 map unit per second, turning at 0.2 rad/s; returns the last time.
int64_t drive(slam::MotionBound& bound, const map::KeyFramePtr& kf, int map_id = 0) {
  int64_t t = 0;
  for (int k = 0; k < 30; ++k) {
    t = k * kFrameNs;
    const double s = static_cast<double>(t) * 1e-9;
    bound.observe(map_id, kf, camera_at(Vec3(s, 0, 0), 0.2 * s), t);
  }
  return t;
}

// The check in a map of id `map_id` (the keyframes of these tests are in none; not culled, so
// the map's table is not read).
std::string check(const slam::MotionBound& bound, int map_id, const SE3& T_c_w, int64_t t_ns) {
  const map::Map m(map_id);
  const map::MapLock lock(m);
  return bound.check(lock, m, T_c_w, t_ns);
}

}  // namespace

TEST(MotionBound, WithoutATrackedFrameEveryPoseIsReachable) {
  slam::MotionBound bound;
  EXPECT_EQ(check(bound, 0, camera_at(Vec3(100, 0, 0)), 0), "");
}

TEST(MotionBound, MeasuresTheSpeedsItWasSeenMovingAt) {
  slam::MotionBound bound;
  drive(bound, keyframe(SE3()));
  EXPECT_NEAR(bound.max_speed(), 1.0, 0.01);
  EXPECT_NEAR(bound.max_turn_rate(), 0.2, 0.005);
}

TEST(MotionBound, RejectsAPoseFartherThanTheCameraCanHaveMovedAndWidensWithTheTimeLost) {
  slam::MotionBound bound;  // 3x the fastest speed, no depth (the keyframe has no points)
  const int64_t t_last = drive(bound, keyframe(SE3()));
  const double x_last = static_cast<double>(t_last) * 1e-9;
  const double yaw_last = 0.2 * x_last;
  // 0.2 s after the last frame: up to 0.6 units away.
  const int64_t t = t_last + 4 * kFrameNs;
  EXPECT_EQ(check(bound, 0, camera_at(Vec3(x_last + 0.5, 0, 0), yaw_last), t), "");
  const std::string why = check(bound, 0, camera_at(Vec3(x_last, 0.8, 0), yaw_last), t);
  EXPECT_NE(why.find("reachable"), std::string::npos) << why;
  // 0.4 s later the same place is reachable.
  EXPECT_EQ(check(bound, 0, camera_at(Vec3(x_last, 0.8, 0), yaw_last), t + 8 * kFrameNs), "");
}

TEST(MotionBound, RejectsATurnBeyondTheTurnRateAndTheFieldOfView) {
  slam::MotionBoundOptions o;
  o.min_angle_rad = 0.5;
  slam::MotionBound bound(o);
  const int64_t t_last = drive(bound, keyframe(SE3()));
  const Vec3 c(static_cast<double>(t_last) * 1e-9, 0, 0);
  const double yaw_last = 0.2 * c.x();
  // 0.1 s lost: 3 x 0.2 rad/s x 0.1 s + 0.5 rad = 0.56 rad.
  const int64_t t = t_last + 2 * kFrameNs;
  EXPECT_EQ(check(bound, 0, camera_at(c, yaw_last + 0.5), t), "");
  EXPECT_NE(check(bound, 0, camera_at(c, yaw_last + 1.2), t).find("turned"), std::string::npos);
  EXPECT_EQ(check(bound, 0, camera_at(c, yaw_last + 1.2), t + 30 * kFrameNs), "");  // 1.6 s: 1.46 rad
}

TEST(MotionBound, AddsAShareOfTheSceneDepth) {
  slam::MotionBound bound;  // a quarter of the depth
  const int64_t t_last = drive(bound, keyframe(SE3(), 4.0));
  const double x_last = static_cast<double>(t_last) * 1e-9;
  // One frame later: 3 x 1 x 0.05 + 0.25 x 4 = 1.15 units.
  EXPECT_EQ(check(bound, 0, camera_at(Vec3(x_last, 1.1, 0), 0.2 * x_last), t_last + kFrameNs), "");
  EXPECT_NE(check(bound, 0, camera_at(Vec3(x_last, 1.2, 0), 0.2 * x_last), t_last + kFrameNs), "");
}

TEST(MotionBound, FollowsTheReferenceKeyframeWhenTheMapIsCorrected) {
  slam::MotionBound bound;
  auto kf = keyframe(SE3());
  const int64_t t_last = drive(bound, kf);
  const double x_last = static_cast<double>(t_last) * 1e-9;
  const SE3 there = camera_at(Vec3(x_last + 5, 0, 0), 0.2 * x_last);
  EXPECT_NE(check(bound, 0, there, t_last + kFrameNs), "");
  // A loop correction moves the keyframe (and the last frame with it) 5 units along x.
  kf->set_pose(camera_at(Vec3(5, 0, 0)));
  EXPECT_EQ(check(bound, 0, there, t_last + kFrameNs), "");
}

TEST(MotionBound, BoundsOnlyTheMapItWasTrackedInAndCanBeTurnedOff) {
  slam::MotionBound bound;
  const int64_t t_last = drive(bound, keyframe(SE3()), 3);
  EXPECT_NE(check(bound, 3, camera_at(Vec3(50, 0, 0)), t_last + kFrameNs), "");
  EXPECT_EQ(check(bound, 4, camera_at(Vec3(50, 0, 0)), t_last + kFrameNs), "");
  slam::MotionBoundOptions off;
  off.speed_factor = 0;
  slam::MotionBound none(off);
  drive(none, keyframe(SE3()));
  EXPECT_EQ(check(none, 0, camera_at(Vec3(50, 0, 0)), t_last + kFrameNs), "");
  bound.reset();
  EXPECT_EQ(check(bound, 3, camera_at(Vec3(50, 0, 0)), t_last + kFrameNs), "");
}
