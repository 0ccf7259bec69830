// The features of one image as tracking and mapping use them: keypoints, their undistorted
// positions, descriptors, and a grid over the undistorted image for fast area queries
// (ORB-SLAM2's Frame::GetFeaturesInArea).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "common/types.h"
#include "feature/scale_levels.h"
#include "geometry/camera.h"

namespace darkslam::feature {

// Axis-aligned bounds of the undistorted image (pixels).
struct ImageBounds {
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  bool contains(const Vec2& px) const { return px.x() >= min_x && px.x() < max_x && px.y() >= min_y && px.y() < max_y; }
};

// Bounds of the undistorted image: the undistorted image corners (as ORB-SLAM2), or the image
// itself for a camera without distortion.
ImageBounds undistorted_bounds(const geometry::PinholeCamera& camera);

struct FrameFeatures {
  static constexpr int kGridCols = 64;  // ORB-SLAM2's FRAME_GRID_COLS / ROWS
  static constexpr int kGridRows = 48;

  std::vector<cv::KeyPoint> keypoints;  // level-0 pixels of the distorted image (extractor output)
  std::vector<Vec2> undistorted_px;     // keypoints[i] with the lens distortion removed
  cv::Mat descriptors;                  // N x 32 CV_8U
  ScaleLevels levels;                   // the extractor's pyramid constants
  ImageBounds bounds;                   // of the undistorted image; the grid spans it

  // Takes the extractor's output. Throws darkslam::Error when descriptors and keypoints
  // disagree in count, descriptors are not N x 32 CV_8U, or an octave is outside `levels`.
  static FrameFeatures build(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors, const ScaleLevels& levels,
                             const geometry::PinholeCamera& camera);
  // Same, for points that are already undistorted (tests, synthetic data): `bounds` given.
  static FrameFeatures build_undistorted(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors,
                                         const ScaleLevels& levels, const ImageBounds& bounds);

  // Same, with the undistorted positions given as they were computed (a saved map): the grid is
  // rebuilt. Error also when undistorted_px and keypoints disagree in count.
  static FrameFeatures restore(std::vector<cv::KeyPoint> keypoints, std::vector<Vec2> undistorted_px,
                               cv::Mat descriptors, const ScaleLevels& levels, const ImageBounds& bounds);

  size_t size() const { return keypoints.size(); }
  bool empty() const { return keypoints.empty(); }
  int level(int i) const { return keypoints[static_cast<size_t>(i)].octave; }
  float angle(int i) const { return keypoints[static_cast<size_t>(i)].angle; }
  const uint8_t* descriptor(int i) const { return descriptors.ptr<uint8_t>(i); }

  // Indices of the keypoints whose undistorted position lies in the square |dx| < r, |dy| < r
  // around (x, y), at levels min_level..max_level (a negative bound means no bound), in
  // increasing index order. Keypoints outside `bounds` are kept in the border cells.
  std::vector<int> features_in_area(double x, double y, double r, int min_level = -1, int max_level = -1) const;
  // Same, into `out` (cleared first) to reuse its allocation.
  void features_in_area(double x, double y, double r, int min_level, int max_level, std::vector<int>& out) const;

 private:
  void assign_grid();
  int cell_x(double x) const;
  int cell_y(double y) const;

  double inv_cell_w_ = 0, inv_cell_h_ = 0;
  std::vector<int> cell_start_;  // CSR layout: cell k holds cell_items_[cell_start_[k] .. cell_start_[k+1])
  std::vector<int> cell_items_;
};

}  // namespace darkslam::feature
