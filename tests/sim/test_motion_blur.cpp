#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/motion_blur.h"

using namespace darkslam;
using namespace darkslam::sim;

namespace {

geometry::PinholeCamera test_camera() {
  io::CameraParams p;
  p.fx = p.fy = 500.0;
  p.cx = 159.5;
  p.cy = 119.5;
  p.width = 320;
  p.height = 240;
  return geometry::PinholeCamera(p);
}

// Dark left half, bright right half (a vertical edge at x = 160).
cv::Mat edge_image() {
  cv::Mat img(240, 320, CV_32FC1, cv::Scalar(0.1f));
  img(cv::Rect(160, 0, 160, 240)).setTo(0.9f);
  return img;
}

Mat33 yaw(double angle_rad) { return Eigen::AngleAxisd(angle_rad, Vec3::UnitY()).toRotationMatrix(); }

}  // namespace

TEST(MotionBlur, InterpolatesPosesBySlerp) {
  io::Trajectory tr;
  tr.push_back({1000, SE3(Quat::Identity(), Vec3(0, 0, 0))});
  tr.push_back({3000, SE3(Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ())), Vec3(2, 0, 0))});
  const SE3 mid = *interpolate_pose(tr, 2000);
  EXPECT_NEAR(mid.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(mid.quat()).angle(), 0.2, 1e-12);
  EXPECT_NEAR(interpolate_pose(tr, 0)->translation().x(), 0.0, 1e-12);
  EXPECT_NEAR(interpolate_pose(tr, 9000)->translation().x(), 2.0, 1e-12);
  EXPECT_FALSE(interpolate_pose({}, 0));
}

TEST(MotionBlur, SubExposureTimesAreCentredOnTheFrame) {
  const auto t = sub_exposure_times(1'000'000'000, 0.04, 4);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0], 1'000'000'000 - 15'000'000);
  EXPECT_EQ(t[3], 1'000'000'000 + 15'000'000);
  EXPECT_EQ(blur_samples_for(0.0), 1);
  EXPECT_EQ(blur_samples_for(10.0), 21);
  EXPECT_EQ(blur_samples_for(1e4), 64);
}

TEST(MotionBlur, NoRotationLeavesTheImageUnchanged) {
  const RotationBlur blur(test_camera());
  const cv::Mat img = edge_image();
  const cv::Mat out = blur.apply(img, {Mat33::Identity(), Mat33::Identity()});
  EXPECT_LT(cv::norm(out, img, cv::NORM_INF), 1e-5);
}

// A yaw sweep of angle a smears a vertical edge at the image centre into a linear ramp of
// width f * a (small angles), and keeps the mean where nothing leaves the image.
TEST(MotionBlur, YawSweepSmearsAnEdgeOverTheExpectedWidth) {
  const RotationBlur blur(test_camera());
  const double sweep = 20.0 / 500.0;  // 20 px at f = 500
  std::vector<Mat33> R;
  const int n = 41;
  for (int j = 0; j < n; ++j) R.push_back(yaw(((j + 0.5) / n - 0.5) * sweep));
  const cv::Mat out = blur.apply(edge_image(), R);
  const auto* row = out.ptr<float>(120);
  EXPECT_NEAR(row[140], 0.1f, 1e-3);  // 20 px left of the edge: untouched
  EXPECT_NEAR(row[180], 0.9f, 1e-3);
  // Half way up the ramp at the edge; a quarter of the way 5 px to the left.
  EXPECT_NEAR(row[160], 0.5f, 0.03);
  EXPECT_NEAR(row[155], 0.1f + 0.8f * 0.25f, 0.04);
  EXPECT_NEAR(row[165], 0.1f + 0.8f * 0.75f, 0.04);
  EXPECT_NEAR(blur.max_displacement_px(yaw(sweep)), 20.0, 2.5);  // corners move a little more
}

TEST(MotionBlur, FlowBlurIsABoxFilterAlongTheFlow) {
  const cv::Mat img = edge_image();
  const cv::Mat flow(img.size(), CV_32FC2, cv::Scalar(10.0f, 0.0f));  // 10 px per frame to the right
  std::vector<double> offsets;
  const int n = 21;
  for (int j = 0; j < n; ++j) offsets.push_back(((j + 0.5) / n - 0.5));  // one frame interval centred
  const cv::Mat out = blur_by_flow(img, flow, cv::Mat(), offsets);
  const auto* row = out.ptr<float>(100);
  EXPECT_NEAR(row[150], 0.1f, 1e-3);
  EXPECT_NEAR(row[170], 0.9f, 1e-3);
  EXPECT_NEAR(row[160], 0.5f, 0.05);
}

TEST(MotionBlur, DenseFlowFindsAShift) {
  cv::Mat a(240, 320, CV_8UC1);
  cv::randu(a, 0, 255);
  cv::GaussianBlur(a, a, cv::Size(0, 0), 2.0);
  cv::Mat b;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 3, 0, 1, -2);
  cv::warpAffine(a, b, shift, a.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  const cv::Mat flow = dense_flow(a, b);
  const cv::Vec2f f = flow.at<cv::Vec2f>(120, 160);
  EXPECT_NEAR(f[0], 3.0, 0.3);
  EXPECT_NEAR(f[1], -2.0, 0.3);
}
