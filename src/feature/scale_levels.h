// The scale pyramid's per-level constants, shared by the extractor, frames and matchers.
//
// Level l is the input image shrunk by scale(l) = scale_factor^l. As ORB-SLAM2, the measurement
// variance of a keypoint found at level l is sigma2(l) = scale(l)^2 (pixels^2 at level 0).
#pragma once

#include <vector>

namespace darkslam::feature {

struct ScaleLevels {
  int n_levels = 0;
  double scale_factor = 1.0;
  std::vector<float> scale;        // scale_factor^l
  std::vector<float> inv_scale;    // 1 / scale(l)
  std::vector<float> sigma2;       // scale(l)^2
  std::vector<float> inv_sigma2;   // 1 / sigma2(l)

  ScaleLevels() = default;
  ScaleLevels(int levels, double factor);
  // Clamps to [0, n_levels - 1]; handy for predicted levels.
  int clamp_level(int level) const { return level < 0 ? 0 : (level >= n_levels ? n_levels - 1 : level); }
};

}  // namespace darkslam::feature
