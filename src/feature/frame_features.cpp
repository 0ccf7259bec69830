#include "feature/frame_features.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace darkslam::feature {

ImageBounds undistorted_bounds(const geometry::PinholeCamera& camera) {
  const double w = camera.width(), h = camera.height();
  if (!camera.has_distortion()) return {0, w, 0, h};
  const Vec2 tl = camera.undistort_pixel({0, 0}), tr = camera.undistort_pixel({w, 0});
  const Vec2 bl = camera.undistort_pixel({0, h}), br = camera.undistort_pixel({w, h});
  return {std::min(tl.x(), bl.x()), std::max(tr.x(), br.x()), std::min(tl.y(), tr.y()), std::max(bl.y(), br.y())};
}

namespace {
void check_inputs(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors, const ScaleLevels& levels) {
  if (!descriptors.empty() && (descriptors.type() != CV_8U || descriptors.cols != 32)) {
    fail("frame features: descriptors of type {} with {} columns (expected N x 32 CV_8U)", descriptors.type(),
         descriptors.cols);
  }
  if (static_cast<size_t>(descriptors.rows) != keypoints.size()) {
    fail("frame features: {} descriptors for {} keypoints", descriptors.rows, keypoints.size());
  }
  for (const cv::KeyPoint& kp : keypoints) {
    if (kp.octave < 0 || kp.octave >= levels.n_levels) {
      fail("frame features: keypoint octave {} outside the {} pyramid levels", kp.octave, levels.n_levels);
    }
    if (!std::isfinite(kp.pt.x) || !std::isfinite(kp.pt.y) || !std::isfinite(kp.angle) || !std::isfinite(kp.size)) {
      fail("frame features: keypoint at ({}, {}) with size {} and angle {}: not finite", kp.pt.x, kp.pt.y, kp.size,
           kp.angle);
    }
  }
}
}  // namespace

FrameFeatures FrameFeatures::build(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors, const ScaleLevels& levels,
                                   const geometry::PinholeCamera& camera) {
  check_inputs(keypoints, descriptors, levels);
  FrameFeatures f;
  f.keypoints = std::move(keypoints);
  f.descriptors = std::move(descriptors);
  f.levels = levels;
  f.bounds = undistorted_bounds(camera);
  f.undistorted_px.resize(f.keypoints.size());
  for (size_t i = 0; i < f.keypoints.size(); ++i) {
    const Vec2 px(f.keypoints[i].pt.x, f.keypoints[i].pt.y);
    f.undistorted_px[i] = camera.has_distortion() ? camera.undistort_pixel(px) : px;
  }
  f.assign_grid();
  return f;
}

FrameFeatures FrameFeatures::build_undistorted(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors,
                                               const ScaleLevels& levels, const ImageBounds& bounds) {
  check_inputs(keypoints, descriptors, levels);
  FrameFeatures f;
  f.keypoints = std::move(keypoints);
  f.descriptors = std::move(descriptors);
  f.levels = levels;
  f.bounds = bounds;
  f.undistorted_px.resize(f.keypoints.size());
  for (size_t i = 0; i < f.keypoints.size(); ++i) f.undistorted_px[i] = Vec2(f.keypoints[i].pt.x, f.keypoints[i].pt.y);
  f.assign_grid();
  return f;
}

FrameFeatures FrameFeatures::restore(std::vector<cv::KeyPoint> keypoints, std::vector<Vec2> undistorted_px,
                                     cv::Mat descriptors, const ScaleLevels& levels, const ImageBounds& bounds) {
  check_inputs(keypoints, descriptors, levels);
  if (undistorted_px.size() != keypoints.size()) {
    fail("frame features: {} undistorted points for {} keypoints", undistorted_px.size(), keypoints.size());
  }
  for (const Vec2& px : undistorted_px) {
    if (!px.allFinite()) fail("frame features: undistorted point ({}, {}) is not finite", px.x(), px.y());
  }
  FrameFeatures f;
  f.keypoints = std::move(keypoints);
  f.undistorted_px = std::move(undistorted_px);
  f.descriptors = std::move(descriptors);
  f.levels = levels;
  f.bounds = bounds;
  f.assign_grid();
  return f;
}

namespace {
// The cell of a coordinate already scaled to cells, clamped before the conversion: a point far
// outside the bounds (or NaN, which goes to 0) must not overflow the int.
int clamp_cell(double c, int n) {
  if (c >= n - 1.0) return n - 1;
  return c > 0.0 ? static_cast<int>(c) : 0;
}
}  // namespace

int FrameFeatures::cell_x(double x) const { return clamp_cell(std::floor((x - bounds.min_x) * inv_cell_w_), kGridCols); }
int FrameFeatures::cell_y(double y) const { return clamp_cell(std::floor((y - bounds.min_y) * inv_cell_h_), kGridRows); }

void FrameFeatures::assign_grid() {
  const double w = bounds.max_x - bounds.min_x, h = bounds.max_y - bounds.min_y;
  if (!(w > 0 && h > 0) || !std::isfinite(w) || !std::isfinite(h)) {
    fail("frame features: image bounds {}x{} (expected a finite, non-empty area)", w, h);
  }
  inv_cell_w_ = kGridCols / w;
  inv_cell_h_ = kGridRows / h;
  const size_t n_cells = static_cast<size_t>(kGridCols) * kGridRows;
  cell_start_.assign(n_cells + 1, 0);
  std::vector<int> cell_of(undistorted_px.size());
  for (size_t i = 0; i < undistorted_px.size(); ++i) {
    cell_of[i] = cell_y(undistorted_px[i].y()) * kGridCols + cell_x(undistorted_px[i].x());
    ++cell_start_[static_cast<size_t>(cell_of[i]) + 1];
  }
  for (size_t k = 0; k < n_cells; ++k) cell_start_[k + 1] += cell_start_[k];
  cell_items_.resize(undistorted_px.size());
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < undistorted_px.size(); ++i) cell_items_[fill[cell_of[i]]++] = static_cast<int>(i);
}

std::vector<int> FrameFeatures::features_in_area(double x, double y, double r, int min_level, int max_level) const {
  std::vector<int> out;
  features_in_area(x, y, r, min_level, max_level, out);
  return out;
}

void FrameFeatures::features_in_area(double x, double y, double r, int min_level, int max_level,
                                     std::vector<int>& out) const {
  out.clear();
  if (cell_start_.empty() || !(r > 0)) return;
  if (!std::isfinite(x) || !std::isfinite(y)) return;
  const int c0 = cell_x(x - r), c1 = cell_x(x + r);
  const int r0 = cell_y(y - r), r1 = cell_y(y + r);
  const bool check_min = min_level > 0, check_max = max_level >= 0;
  for (int row = r0; row <= r1; ++row) {
    for (int col = c0; col <= c1; ++col) {
      const size_t k = static_cast<size_t>(row) * kGridCols + col;
      for (int j = cell_start_[k]; j < cell_start_[k + 1]; ++j) {
        const int i = cell_items_[static_cast<size_t>(j)];
        const int octave = keypoints[static_cast<size_t>(i)].octave;
        if ((check_min && octave < min_level) || (check_max && octave > max_level)) continue;
        const Vec2& p = undistorted_px[static_cast<size_t>(i)];
        if (std::abs(p.x() - x) < r && std::abs(p.y() - y) < r) out.push_back(i);
      }
    }
  }
  std::sort(out.begin(), out.end());
}

}  // namespace darkslam::feature
