// Descriptor matching for ORB features (ORB-SLAM2's ORBmatcher, written anew and decoupled from
// map points and keyframes: callers pass features, predicted positions and descriptors).
//
//   hamming256 ................ distance between two 256-bit descriptors
//   match_brute_force ......... all against all, ratio test and cross-check
//   match_for_initialization .. two frames, window around the previous match (SearchForInitialization)
//   search_by_projection ...... predicted pixel + level + descriptor against a frame (SearchByProjection)
//   search_epipolar ........... two keyframes, epipolar constraint (SearchForTriangulation)
//   match_by_groups ........... only within the same vocabulary node (SearchByBoW's hook)
//
// Matchers that take FrameFeatures work on undistorted positions; orientation checks use the
// keypoint angles (degrees).
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "common/types.h"
#include "feature/frame_features.h"

namespace darkslam::feature {

// ORB-SLAM2's distance thresholds (bits of 256).
constexpr int TH_HIGH = 100;
constexpr int TH_LOW = 50;
// Bins of the rotation-consistency histogram (12 degrees each).
constexpr int kRotationBins = 30;

// Hamming distance of two 32-byte descriptors. Out of line, in a version for CPUs with the
// popcount instruction and one without (chosen when the program loads): inline, without
// -mpopcnt, std::popcount compiles to four calls of libgcc's table-based __popcountdi2.
int hamming256(const uint8_t* a, const uint8_t* b);
inline int hamming256(const cv::Mat& a, int row_a, const cv::Mat& b, int row_b) {
  return hamming256(a.ptr<uint8_t>(row_a), b.ptr<uint8_t>(row_b));
}
// Distances from `query` to `n` descriptors stored `stride` bytes apart (uses the CPU's
// popcount instruction where it has one).
void hamming256_many(const uint8_t* query, const uint8_t* rows, size_t n, size_t stride, int* out);

struct Match {
  int i1 = -1;  // index in the first set
  int i2 = -1;  // index in the second set
  int distance = 0;
  bool operator==(const Match&) const = default;
};

// Every descriptor of d1 against every one of d2 (both N x 32 CV_8U). A match i1 -> i2 is the
// nearest neighbour of i1; it is kept when its distance is at most max_distance, below
// `ratio` times the second nearest (ratio >= 1 disables the test), and, with cross_check,
// when i1 is also the nearest neighbour of i2. Sorted by i1.
std::vector<Match> match_brute_force(const cv::Mat& d1, const cv::Mat& d2, double ratio = 0.8, bool cross_check = true,
                                     int max_distance = 256);

// Keeps matches whose angle difference falls in the three most populated of kRotationBins bins
// (the 2nd and 3rd only with at least 10% of the 1st's count), as ORB-SLAM2. Angle differences
// are angle1 - angle2 in degrees; returns a flag per entry (true = consistent).
std::vector<bool> rotation_consistent(const std::vector<float>& angle_differences_deg);

// True when keypoints a and b of `frame` lie within `sigmas` sigmas (of the coarser of their
// levels) of each other: the same corner found at two levels, not two look-alikes (the
// distinct-place ratio tests of the projection and epipolar searches).
bool same_place(const FrameFeatures& frame, int a, int b, double sigmas);

// Monocular initialization (ORB-SLAM2 SearchForInitialization). For each keypoint i1 of f1 at a
// level up to max_level (0: the finest only, as ORB-SLAM2), candidates are the keypoints of f2
// at the same level within `window` px (level 0) of prev_matched_px[i1]; the
// best must be within TH_LOW and below nn_ratio times the second best; a keypoint of f2 goes to
// the closer of two claimants. With check_orientation, the rotation histogram removes
// inconsistent matches. Output: matches12[i1] = i2 or -1; prev_matched_px[i1] becomes the
// matched position in f2 (unchanged where unmatched). prev_matched_px must have f1.size()
// entries (initially f1's own undistorted positions). Returns the number of matches.
int match_for_initialization(const FrameFeatures& f1, const FrameFeatures& f2, std::vector<Vec2>& prev_matched_px,
                             std::vector<int>& matches12, double window = 100, double nn_ratio = 0.9,
                             bool check_orientation = true, int max_level = 0);

// Something predicted to be seen in a frame: a map point, a last-frame keypoint, ...
struct ProjectionQuery {
  Vec2 px;                              // predicted undistorted pixel
  int level = 0;                        // predicted pyramid level
  const uint8_t* descriptor = nullptr;  // 32 bytes, owned by the caller
  double radius_factor = 1.0;           // per-query multiplier of the window (e.g. viewing angle)
  float angle_deg = -1.0f;              // reference keypoint angle for the orientation check (<0: none)
};

struct ProjectionSearchOptions {
  // Window half-size in level-0 px, multiplied by scale(level) of the query and radius_factor.
  double radius = 1.0;
  // Levels searched: level - levels_below .. level + levels_above (ORB-SLAM2's local-map search
  // uses 1 / 0; its motion-model search 1 / 1).
  int levels_below = 1;
  int levels_above = 0;
  int max_distance = TH_HIGH;
  // Ratio test as ORB-SLAM2: rejected when best and second best lie at the same level and
  // best > nn_ratio * second (1 disables it).
  double nn_ratio = 0.8;
  // > 0: the ratio test compares the best with the best candidate of any level lying more than
  // distinct_sigmas sigmas (of the coarser level) away from it: a look-alike elsewhere in the
  // window (repeated texture) rejects the match, the same corner at another level does not.
  double distinct_sigmas = 0.0;
  // A keypoint answers at most one query (the one with the smaller distance).
  bool unique = true;
  // Rotation-consistency histogram over queries that carry angle_deg.
  bool check_orientation = false;
};

// For each query, the index of the matched keypoint of `frame`, or -1.
std::vector<int> search_by_projection(const std::vector<ProjectionQuery>& queries, const FrameFeatures& frame,
                                      const ProjectionSearchOptions& options = {});
// Same, skipping keypoints whose `taken` flag is set (taken.size() == frame.size()); the
// matched keypoints are flagged taken on return.
std::vector<int> search_by_projection(const std::vector<ProjectionQuery>& queries, const FrameFeatures& frame,
                                      const ProjectionSearchOptions& options, std::vector<uint8_t>& taken);

// Epipolar geometry between keyframes 1 and 2 for search_epipolar.
struct EpipolarGeometry {
  Mat33 F12;                     // x1^T F12 x2 = 0 on undistorted pixels
  std::optional<Vec2> epipole2;  // camera 1's centre seen in image 2 (none when at infinity)
};
// From the two world-to-camera poses and the intrinsic matrix K (undistorted pixels).
EpipolarGeometry epipolar_geometry(const SE3& T_c1_w, const SE3& T_c2_w, const Mat33& K);
// From a fundamental matrix alone (the epipole is F12's right null vector).
EpipolarGeometry epipolar_geometry(const Mat33& F12);

struct EpipolarSearchOptions {
  int max_distance = TH_LOW;
  // Squared distance to the epipolar line below chi2 * sigma2(level of the keypoint in image 2).
  double chi2 = 3.84;
  // Candidates closer to the epipole than epipole_radius * sqrt(scale(level)) px are skipped
  // (their depth is ill-conditioned; ORB-SLAM2's 100 * scale squared-pixel test).
  double epipole_radius = 10.0;
  bool check_orientation = true;
  // Repeated texture (checkerboards, shelves, tiles) puts look-alike keypoints on the same
  // epipolar line, and the wrong one triangulates a point at a wrong depth that passes every
  // reprojection test. A match is kept only when its distance is below nn_ratio times that of
  // the best other candidate on the line at a different place (more than distinct_sigmas
  // sigmas of its level away: the same corner found at the next pyramid level is no rival).
  // 1 (or more): no test, as ORB-SLAM2.
  double nn_ratio = 1.0;
  double distinct_sigmas = 3.0;
};

// Pairs (i1, i2) for triangulation (ORB-SLAM2 SearchForTriangulation without its BoW
// pre-selection unless groups are given): for every usable keypoint of f1 the closest usable
// keypoint of f2 by descriptor that satisfies the epipolar constraint; one match per keypoint
// of f2 (the closer claimant). usable1/usable2: nullptr or one flag per keypoint (e.g. "has no
// map point yet"). groups1/groups2: restrict candidates to the same vocabulary node.
using FeatureGroups = std::map<uint32_t, std::vector<int>>;  // node id -> feature indices
std::vector<Match> search_epipolar(const FrameFeatures& f1, const FrameFeatures& f2, const EpipolarGeometry& geometry,
                                   const EpipolarSearchOptions& options = {},
                                   const std::vector<uint8_t>* usable1 = nullptr,
                                   const std::vector<uint8_t>* usable2 = nullptr,
                                   const FeatureGroups* groups1 = nullptr, const FeatureGroups* groups2 = nullptr);

struct GroupMatchOptions {
  int max_distance = TH_LOW;
  double nn_ratio = 0.6;  // best < nn_ratio * second best within the group
  bool check_orientation = true;
};

// Bag-of-words guided matching (the hook ORB-SLAM2's SearchByBoW fills): features are compared
// only with features of the other set under the same group id (a vocabulary node, as in
// DBoW2's FeatureVector). Best within max_distance and the ratio test, one match per feature
// of f2 (the closer claimant), then the rotation check. usable1/usable2 as in search_epipolar.
std::vector<Match> match_by_groups(const FrameFeatures& f1, const FeatureGroups& groups1, const FrameFeatures& f2,
                                   const FeatureGroups& groups2, const GroupMatchOptions& options = {},
                                   const std::vector<uint8_t>* usable1 = nullptr,
                                   const std::vector<uint8_t>* usable2 = nullptr);

}  // namespace darkslam::feature
