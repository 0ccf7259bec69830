#include <gtest/gtest.h>

#include "common/error.h"
#include "geometry/camera.h"

using namespace darkslam;
using namespace darkslam::geometry;

namespace {
io::CameraParams tum_fr1() {
  io::CameraParams c;
  c.fx = 517.306408, c.fy = 516.469215, c.cx = 318.643040, c.cy = 255.313989;
  c.k1 = 0.262383, c.k2 = -0.953104, c.p1 = -0.005358, c.p2 = 0.002628, c.k3 = 1.163314;
  c.width = 640, c.height = 480;
  return c;
}
}  // namespace

TEST(PinholeCamera, UndistortDistortRoundTripOverTheImage) {
  const PinholeCamera cam(tum_fr1());
  double worst = 0;
  for (int v = 0; v < 480; v += 16) {
    for (int u = 0; u < 640; u += 16) {
      const Vec2 px(u, v);
      const Vec3 bearing = cam.unproject(px);
      const Vec2 back = cam.project(bearing);
      worst = std::max(worst, (back - px).norm());
    }
  }
  EXPECT_LT(worst, 1e-6) << "pixel -> bearing -> pixel";
}

TEST(PinholeCamera, ProjectionMatchesModelEquations) {
  const PinholeCamera cam(tum_fr1());
  const Vec3 p(0.3, -0.2, 1.5);
  const double x = 0.2, y = -0.2 / 1.5;
  const double r2 = x * x + y * y;
  const auto c = tum_fr1();
  const double radial = 1 + c.k1 * r2 + c.k2 * r2 * r2 + c.k3 * r2 * r2 * r2;
  const double xd = x * radial + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x);
  const double yd = y * radial + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y;
  const Vec2 px = cam.project(p);
  EXPECT_NEAR(px.x(), c.fx * xd + c.cx, 1e-9);
  EXPECT_NEAR(px.y(), c.fy * yd + c.cy, 1e-9);
  // Undistorted pixel equals the ideal pinhole projection.
  EXPECT_LT((cam.undistort_pixel(px) - cam.project_undistorted(p)).norm(), 1e-6);
}

TEST(PinholeCamera, NoDistortionIsIdentity) {
  io::CameraParams c;
  c.fx = c.fy = 500, c.cx = 320, c.cy = 240, c.width = 640, c.height = 480;
  const PinholeCamera cam(c);
  EXPECT_FALSE(cam.has_distortion());
  EXPECT_EQ(cam.undistort_pixel(Vec2(10, 20)), Vec2(10, 20));
  EXPECT_TRUE(cam.in_image(Vec2(0, 0)));
  EXPECT_FALSE(cam.in_image(Vec2(640, 10)));
}

TEST(PinholeCamera, RejectsBadParameters) {
  io::CameraParams c = tum_fr1();
  c.fx = 0;
  EXPECT_THROW(PinholeCamera{c}, Error);
  c = tum_fr1();
  c.width = 0;
  EXPECT_THROW(PinholeCamera{c}, Error);
}
