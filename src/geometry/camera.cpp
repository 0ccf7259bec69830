#include "geometry/camera.h"

#include <cmath>

#include "common/error.h"

namespace darkslam::geometry {

PinholeCamera::PinholeCamera(const io::CameraParams& p)
    : params_(p), fx_(p.fx), fy_(p.fy), cx_(p.cx), cy_(p.cy), k1_(p.k1), k2_(p.k2), p1_(p.p1), p2_(p.p2),
      k3_(p.k3), width_(p.width), height_(p.height) {
  if (!(fx_ > 0) || !(fy_ > 0)) fail("camera focal lengths must be positive (fx {}, fy {})", fx_, fy_);
  if (width_ <= 0 || height_ <= 0) fail("camera image size unknown (Camera.width/height {}x{})", width_, height_);
}

Mat33 PinholeCamera::K() const {
  Mat33 K;
  K << fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1;
  return K;
}

Vec2 PinholeCamera::distort(const Vec2& xn) const {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1_ + r2 * (k2_ + r2 * k3_));
  return {x * radial + 2 * p1_ * x * y + p2_ * (r2 + 2 * x * x),
          y * radial + p1_ * (r2 + 2 * y * y) + 2 * p2_ * x * y};
}

Vec2 PinholeCamera::undistort_normalized(const Vec2& xd) const {
  if (!has_distortion()) return xd;
  Vec2 x = xd;
  for (int it = 0; it < 20; ++it) {
    const double u = x.x(), v = x.y();
    const double r2 = u * u + v * v;
    const double radial = 1 + r2 * (k1_ + r2 * (k2_ + r2 * k3_));
    const double dradial = k1_ + r2 * (2 * k2_ + 3 * k3_ * r2);  // d radial / d r2
    const Vec2 f = distort(x) - xd;
    Mat22 J;
    J(0, 0) = radial + 2 * u * u * dradial + 2 * p1_ * v + 6 * p2_ * u;
    J(0, 1) = 2 * u * v * dradial + 2 * p1_ * u + 2 * p2_ * v;
    J(1, 0) = 2 * u * v * dradial + 2 * p1_ * u + 2 * p2_ * v;
    J(1, 1) = radial + 2 * v * v * dradial + 6 * p1_ * v + 2 * p2_ * u;
    const Vec2 step = J.partialPivLu().solve(f);
    x -= step;
    if (step.squaredNorm() < 1e-24) break;
  }
  return x;
}

Vec2 PinholeCamera::project(const Vec3& p_c) const {
  const Vec2 d = distort(Vec2(p_c.x() / p_c.z(), p_c.y() / p_c.z()));
  return {fx_ * d.x() + cx_, fy_ * d.y() + cy_};
}

Vec2 PinholeCamera::undistort_pixel(const Vec2& px) const {
  const Vec2 xn = undistort_normalized(Vec2((px.x() - cx_) / fx_, (px.y() - cy_) / fy_));
  return {fx_ * xn.x() + cx_, fy_ * xn.y() + cy_};
}

void PinholeCamera::undistort_pixels(const std::vector<Vec2>& px, std::vector<Vec2>& out) const {
  out.resize(px.size());
  for (size_t i = 0; i < px.size(); ++i) out[i] = undistort_pixel(px[i]);
}

Vec3 PinholeCamera::unproject(const Vec2& px) const {
  const Vec2 xn = undistort_normalized(Vec2((px.x() - cx_) / fx_, (px.y() - cy_) / fy_));
  return Vec3(xn.x(), xn.y(), 1.0).normalized();
}

}  // namespace darkslam::geometry
