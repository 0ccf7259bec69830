// CPU renderer for Scene: per-pixel ray casting organised like a rasterizer. Each front-facing
// face is clipped to the near plane and projected to a screen rectangle; only the pixels in
// that rectangle test the face (ray-plane intersection and a bounds check) against a depth
// buffer. Shading is deferred to the visible surface: trilinear mip-mapped reflectance, direct
// light from the lamps with the inverse-square law and Lambert's cosine, plus the room's
// inter-reflected light. Pixels on a geometric edge are shaded from four sub-pixel rays on a
// rotated grid (anti-aliasing). Ideal pinhole camera; pixel centres at integer coordinates (OpenCV).
//
// Not modelled: shadows, specular reflection, lens distortion and blur.
#pragma once

#include <opencv2/core/mat.hpp>

#include "common/types.h"
#include "io/settings.h"
#include "sim/scene.h"

namespace darkslam::sim {

class Renderer {
 public:
  Renderer(const Scene& scene, const io::CameraParams& camera);

  // Luminance [cd/m^2] of the surface seen by each pixel (CV_32FC1), and optionally the depth
  // (camera z, metres, CV_32FC1; 0 where nothing was hit).
  void render(const SE3& T_w_c, cv::Mat& luminance, cv::Mat* depth = nullptr) const;

  const io::CameraParams& camera() const { return camera_; }

 private:
  float shade(int face, const Vec3& origin_w, const Vec3& direction_w, double t, double pixel_angle) const;

  const Scene& scene_;
  io::CameraParams camera_;
  double indirect_lx_;
};

}  // namespace darkslam::sim
