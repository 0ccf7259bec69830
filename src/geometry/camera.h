// Pinhole camera with radial-tangential (Brown-Conrady, OpenCV order k1 k2 p1 p2 k3) distortion.
//
// Pixel coordinates follow OpenCV: the centre of the top-left pixel is (0, 0).
//   normalized x = (X/Z, Y/Z); r^2 = x^2 + y^2
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + [2 p1 x y + p2 (r^2 + 2 x^2), p1 (r^2 + 2 y^2) + 2 p2 x y]
//   u = fx x_d + cx, v = fy y_d + cy
#pragma once

#include <vector>

#include "common/types.h"
#include "io/settings.h"

namespace darkslam::geometry {

class PinholeCamera {
 public:
  PinholeCamera() = default;
  // Error for non-positive focal lengths or missing image size.
  explicit PinholeCamera(const io::CameraParams& params);

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  Mat33 K() const;
  bool has_distortion() const { return k1_ != 0 || k2_ != 0 || p1_ != 0 || p2_ != 0 || k3_ != 0; }
  const io::CameraParams& params() const { return params_; }

  // Normalized image plane <-> distorted normalized coordinates.
  Vec2 distort(const Vec2& xn) const;
  // Inverse of distort() by Gauss-Newton; accurate to ~1e-10 within the image.
  Vec2 undistort_normalized(const Vec2& xd) const;

  // Camera-frame point to distorted pixel (no check of Z > 0).
  Vec2 project(const Vec3& p_c) const;
  // Camera-frame point to undistorted (ideal pinhole) pixel.
  Vec2 project_undistorted(const Vec3& p_c) const {
    return {fx_ * p_c.x() / p_c.z() + cx_, fy_ * p_c.y() / p_c.z() + cy_};
  }
  // Distorted pixel to undistorted pixel (same K, distortion removed).
  Vec2 undistort_pixel(const Vec2& px) const;
  void undistort_pixels(const std::vector<Vec2>& px, std::vector<Vec2>& out) const;
  // Distorted pixel to unit bearing vector in the camera frame.
  Vec3 unproject(const Vec2& px) const;

  bool in_image(const Vec2& px, double border = 0.0) const {
    return px.x() >= border && px.y() >= border && px.x() <= width_ - 1 - border && px.y() <= height_ - 1 - border;
  }

 private:
  io::CameraParams params_;
  double fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0;
  double k1_ = 0, k2_ = 0, p1_ = 0, p2_ = 0, k3_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace darkslam::geometry
