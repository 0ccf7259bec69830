// Orientation and steered BRIEF for ORB keypoints (Rublee et al., ICCV 2011, Sec. 3-4).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace darkslam::feature {

constexpr int kOrbPatchSize = 31;    // side of the descriptor patch
constexpr int kOrbHalfPatch = 15;    // radius of the orientation disc
constexpr int kOrbEdgeThreshold = 19;  // keypoints keep this far from a level's border
constexpr int kOrbDescriptorBytes = 32;

// 256 point pairs (x1, y1, x2, y2) in [-13, 13]^2 for the binary tests, drawn once from an
// isotropic Gaussian with sigma = 31/5 (BRIEF's "G II" sampling, Calonder et al. 2010) by a
// fixed-seed generator, so every build produces the same pattern.
const std::array<int8_t, 4 * 256>& brief_pattern();

// Half-widths of the orientation disc: u_max[v] for v = 0..15.
const std::array<int, kOrbHalfPatch + 1>& orientation_disc();

// Intensity-centroid angle in degrees [0, 360) of the disc of radius 15 around pixel `pt` of
// `image` (CV_8UC1; pt at least 15 px from every border).
float intensity_centroid_angle(const cv::Mat& image, cv::Point pt);

// Steered BRIEF of every keypoint (coordinates of `smoothed`, angle in degrees) into the rows
// of `out` (keypoints.size() x 32 CV_8U, allocated by the caller). Bit j of byte b is the test
// smoothed(p1) < smoothed(p2) of pair 8b + j, with both points rotated by the angle.
void steered_brief(const cv::Mat& smoothed, const std::vector<cv::KeyPoint>& keypoints, cv::Mat& out);

}  // namespace darkslam::feature
