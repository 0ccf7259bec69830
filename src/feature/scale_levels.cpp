#include "feature/scale_levels.h"

#include <cmath>

#include "common/error.h"

namespace darkslam::feature {

ScaleLevels::ScaleLevels(int levels, double factor) : n_levels(levels), scale_factor(factor) {
  if (levels < 1) fail("scale pyramid: {} levels (expected at least 1)", levels);
  if (!(factor > 1.0) || !std::isfinite(std::pow(factor, levels - 1))) {
    fail("scale pyramid: scale factor {} for {} levels (expected a value above 1 whose powers stay finite)", factor,
         levels);
  }
  scale.resize(levels);
  inv_scale.resize(levels);
  sigma2.resize(levels);
  inv_sigma2.resize(levels);
  for (int l = 0; l < levels; ++l) {
    const double s = std::pow(factor, l);
    scale[l] = static_cast<float>(s);
    inv_scale[l] = static_cast<float>(1.0 / s);
    sigma2[l] = static_cast<float>(s * s);
    inv_sigma2[l] = static_cast<float>(1.0 / (s * s));
  }
}

}  // namespace darkslam::feature
