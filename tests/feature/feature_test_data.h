// Images shared by the feature tests.
#pragma once

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace darkslam::test {

// Frame `index` (0-based, timestamp order) of ../shared/data/tum_fr1_rpy as 8-bit gray; empty
// when the shared data is absent (callers use DARKSLAM_REQUIRE_SHARED first).
cv::Mat tum_rpy_frame(size_t index);

// A 640x480 synthetic texture: smoothed uniform noise with the given amplitude, fixed seed.
cv::Mat noise_texture(cv::Size size, double amplitude, uint64_t seed);

}  // namespace darkslam::test
