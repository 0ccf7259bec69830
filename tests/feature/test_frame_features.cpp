#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "common/error.h"
#include "feature/frame_features.h"
#include "synthetic_features.h"

using namespace darkslam;
using namespace darkslam::feature;

TEST(FrameFeatures, AreaQueryAgreesWithExhaustiveSearch) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-5, 645), uy(-5, 485);
  std::uniform_int_distribution<int> level(0, 7);
  std::vector<cv::KeyPoint> kps;
  for (int i = 0; i < 2000; ++i) kps.push_back(test::keypoint(ux(rng), uy(rng), level(rng)));
  const FrameFeatures f = test::make_features(kps, test::random_descriptors(2000, rng));
  std::uniform_real_distribution<double> ur(1, 60);
  for (int trial = 0; trial < 200; ++trial) {
    const double x = ux(rng), y = uy(rng), r = ur(rng);
    const int min_level = trial % 3 == 0 ? -1 : level(rng);
    const int max_level = trial % 4 == 0 ? -1 : std::max(min_level, level(rng));
    std::vector<int> expected;
    for (int i = 0; i < 2000; ++i) {
      const auto& p = f.undistorted_px[static_cast<size_t>(i)];
      if (std::abs(p.x() - x) >= r || std::abs(p.y() - y) >= r) continue;
      if (min_level > 0 && f.level(i) < min_level) continue;
      if (max_level >= 0 && f.level(i) > max_level) continue;
      expected.push_back(i);
    }
    ASSERT_EQ(f.features_in_area(x, y, r, min_level, max_level), expected)
        << "x " << x << " y " << y << " r " << r << " levels " << min_level << ".." << max_level;
  }
}

TEST(FrameFeatures, UndistortsWithTheCameraAndSpansItsBounds) {
  io::CameraParams c;
  c.fx = 517.306408, c.fy = 516.469215, c.cx = 318.643040, c.cy = 255.313989;
  c.k1 = 0.262383, c.k2 = -0.953104, c.p1 = -0.005358, c.p2 = 0.002628, c.k3 = 1.163314;
  c.width = 640, c.height = 480;
  const geometry::PinholeCamera camera(c);
  std::mt19937 rng(6);
  std::vector<cv::KeyPoint> kps = {test::keypoint(5, 5, 0), test::keypoint(320, 240, 1), test::keypoint(630, 470, 2)};
  const FrameFeatures f = FrameFeatures::build(kps, test::random_descriptors(3, rng), ScaleLevels(8, 1.2), camera);
  for (size_t i = 0; i < kps.size(); ++i) {
    const Vec2 expected = camera.undistort_pixel(Vec2(kps[i].pt.x, kps[i].pt.y));
    EXPECT_LT((f.undistorted_px[i] - expected).norm(), 1e-9);
  }
  const ImageBounds b = undistorted_bounds(camera);
  EXPECT_EQ(f.bounds.min_x, b.min_x);
  EXPECT_GT(std::abs(b.min_x), 1.0);  // this lens has visible distortion: the bounds move
  EXPECT_GT(std::abs(b.max_x - 640.0), 1.0);
  for (size_t i = 0; i < kps.size(); ++i) {
    const auto found = f.features_in_area(f.undistorted_px[i].x(), f.undistorted_px[i].y(), 2.0);
    ASSERT_EQ(found.size(), 1u);
    EXPECT_EQ(found[0], static_cast<int>(i));
  }
}

TEST(FrameFeatures, RejectsInconsistentInput) {
  std::mt19937 rng(7);
  std::vector<cv::KeyPoint> kps = {test::keypoint(10, 10, 0), test::keypoint(20, 20, 0)};
  EXPECT_THROW(test::make_features(kps, test::random_descriptors(3, rng)), Error);
  kps[1].octave = 8;
  EXPECT_THROW(test::make_features(kps, test::random_descriptors(2, rng)), Error);
  kps[1].octave = 0;
  EXPECT_THROW(test::make_features(kps, cv::Mat(2, 16, CV_8U, cv::Scalar(0))), Error);
  EXPECT_NO_THROW(test::make_features(kps, test::random_descriptors(2, rng)));
}

// Found by fuzz_map: a map file's keypoints and bounds are outside input; NaN or huge values
// must be refused (they overflowed the grid's int cell index).
TEST(FrameFeatures, RestoreRefusesNonFiniteInput) {
  std::mt19937 rng(7);
  const std::vector<cv::KeyPoint> kps = {test::keypoint(10, 10, 0), test::keypoint(20, 20, 0)};
  const ScaleLevels levels(8, 1.2);
  const ImageBounds bounds{0, 640, 0, 480};
  auto restore = [&](std::vector<Vec2> und, ImageBounds b) {
    return FrameFeatures::restore(kps, std::move(und), test::random_descriptors(2, rng), levels, b);
  };
  EXPECT_NO_THROW(restore({{10, 10}, {20, 20}}, bounds));
  EXPECT_THROW(restore({{10, 10}, {std::nan(""), 20}}, bounds), Error);
  EXPECT_THROW(restore({{10, 10}, {20, 20}}, ImageBounds{0, std::numeric_limits<double>::infinity(), 0, 480}), Error);
  // Far outside the bounds but finite: kept (in a border cell), found by no query near the image.
  const FrameFeatures far = restore({{10, 10}, {1.5e303, -1e300}}, bounds);
  EXPECT_TRUE(far.features_in_area(639, 1, 5).empty());
  EXPECT_EQ(far.features_in_area(10, 10, 1).size(), 1u);
  EXPECT_THROW(ScaleLevels(8, 1e300), Error);
}
