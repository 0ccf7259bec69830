#include "slam/initializer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "feature/matcher.h"

namespace darkslam::slam {

Initializer::Initializer(const SlamOptions& options, const geometry::PinholeCamera& camera)
    : options_(options), camera_(camera) {}

int Initializer::points_needed(int reference_keypoints) const {
  const int share = static_cast<int>(std::lround(kMatchShare * reference_keypoints));
  return std::clamp(share, options_.two_view.min_triangulated, options_.two_view.min_matches);
}

InitializationResult Initializer::process(const Frame& frame) {
  InitializationResult r;
  const int n_kp = static_cast<int>(frame.size());
  if (!reference_) {
    if (n_kp <= options_.init_min_keypoints) {
      r.status = fmt::format("too few keypoints to start ({} <= {})", n_kp, options_.init_min_keypoints);
      return r;
    }
    reference_ = frame;
    prev_matched_px_ = frame.features->undistorted_px;
    r.status = fmt::format("reference frame set ({} keypoints)", n_kp);
    return r;
  }
  if (n_kp <= options_.init_min_keypoints) {
    r.status = fmt::format("too few keypoints ({} <= {}); reference dropped", n_kp, options_.init_min_keypoints);
    reference_.reset();
    return r;
  }
  if (frame.index - reference_->index > static_cast<size_t>(options_.init_max_frames)) {
    reference_ = frame;
    prev_matched_px_ = frame.features->undistorted_px;
    r.status = fmt::format("reference older than {} frames replaced", options_.init_max_frames);
    return r;
  }
  std::vector<int> matches12;
  const int n_matches = feature::match_for_initialization(*reference_->features, *frame.features, prev_matched_px_,
                                                          matches12, options_.init_search_window, 0.9f, true);
  r.min_points = points_needed(static_cast<int>(reference_->size()));
  if (n_matches < r.min_points) {
    r.status = fmt::format("too few matches with the reference ({} < {}); new reference", n_matches, r.min_points);
    reference_ = frame;
    prev_matched_px_ = frame.features->undistorted_px;
    return r;
  }
  std::vector<Vec2> p1, p2;
  for (size_t i = 0; i < matches12.size(); ++i) {
    if (matches12[i] < 0) continue;
    r.pairs.emplace_back(static_cast<int>(i), matches12[i]);
    p1.push_back(reference_->features->undistorted_px[i]);
    p2.push_back(frame.features->undistorted_px[static_cast<size_t>(matches12[i])]);
  }
  geometry::TwoViewOptions tv = options_.two_view;
  tv.min_matches = r.min_points;
  tv.seed = options_.seed + attempt_++;
  r.two_view = geometry::reconstruct_two_view(p1, p2, camera_.K(), tv);
  if (!r.two_view.ok) {
    r.status = fmt::format("{} matches: {}", n_matches, r.two_view.failure);
    return r;
  }
  r.ok = true;
  r.status = fmt::format("initialized from frames {} and {}: {} (R_H {:.2f}), {} points, parallax {:.1f} deg",
                         reference_->index, frame.index,
                         r.two_view.model == geometry::TwoViewModel::Homography ? "homography" : "fundamental",
                         r.two_view.score_ratio_h, r.two_view.n_triangulated, r.two_view.parallax_deg);
  r.reference = *reference_;
  r.matches12 = std::move(matches12);
  reference_.reset();
  return r;
}

}  // namespace darkslam::slam
