#include "slam/initializer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "feature/matcher.h"

namespace darkslam::slam {

Initializer::Initializer(const SlamOptions& options, const geometry::PinholeCamera& camera)
    : options_(options), camera_(camera) {}

int Initializer::points_needed(int reference_keypoints) const {
  const int share = static_cast<int>(std::lround(options_.init_match_share * reference_keypoints));
  return std::clamp(share, options_.two_view.min_triangulated, options_.two_view.min_matches);
}

int Initializer::max_match_level() const {
  return options_.init_match_levels == 0 ? std::numeric_limits<int>::max() : options_.init_match_levels - 1;
}

void Initializer::set_reference(const Frame& frame) {
  reference_ = frame;
  prev_matched_px_ = frame.features->undistorted_px;
  ambiguity_.reset();
}

std::optional<InitializationResult> Initializer::resolve_ambiguity(const Frame& frame, const std::vector<int>& matches12,
                                                                   int min_points, std::string& why) const {
  const Ambiguity& a = *ambiguity_;
  std::vector<std::optional<Vec2>> px3(a.pairs.size());
  for (size_t k = 0; k < a.pairs.size(); ++k) {
    const int j = matches12[static_cast<size_t>(a.pairs[k].first)];
    if (j >= 0) px3[k] = frame.features->undistorted_px[static_cast<size_t>(j)];
  }
  geometry::TwoViewOptions tv = options_.two_view;
  tv.min_triangulated = std::max(tv.min_triangulated, min_points);
  const geometry::ThirdViewResult t = geometry::resolve_with_third_view(a.candidates, px3, camera_.K(), a.planar, tv);
  if (!t.ok) {
    why = t.failure;
    return std::nullopt;
  }
  // The map starts from the reference and this frame: the chosen candidate's points, in its
  // scale, with the observations this frame confirmed.
  const geometry::MotionCandidate& c = a.candidates[static_cast<size_t>(t.best)];
  InitializationResult r;
  r.ok = true;
  r.min_points = min_points;
  r.two_view.ok = true;
  r.two_view.model = a.planar ? geometry::TwoViewModel::Homography : geometry::TwoViewModel::Fundamental;
  r.two_view.T_c2_c1 = t.T_c3_c1;
  r.two_view.parallax_deg = c.parallax_deg;
  r.matches12.assign(matches12.size(), -1);
  for (size_t k = 0; k < a.pairs.size(); ++k) {
    if (!t.inlier[k]) continue;
    const int i1 = a.pairs[k].first;
    const int j = matches12[static_cast<size_t>(i1)];
    r.pairs.emplace_back(i1, j);
    r.matches12[static_cast<size_t>(i1)] = j;
    r.two_view.points_c1.push_back(c.points_c1[k]);
    r.two_view.triangulated.push_back(true);
  }
  r.two_view.n_triangulated = static_cast<int>(r.pairs.size());
  int second = 0;
  for (size_t i = 0; i < t.inliers.size(); ++i)
    if (static_cast<int>(i) != t.best) second = std::max(second, t.inliers[i]);
  r.status = fmt::format("initialized from frames {} and {}: frame {}'s ambiguous motion resolved by this view "
                         "({} against {} points register), {} points",
                         reference_->index, frame.index, a.frame_index, t.inliers[static_cast<size_t>(t.best)], second,
                         r.two_view.n_triangulated);
  r.reference = *reference_;
  return r;
}

InitializationResult Initializer::process(const Frame& frame) {
  InitializationResult r;
  const int n_kp = static_cast<int>(frame.size());
  if (!reference_) {
    if (n_kp <= options_.init_min_keypoints) {
      r.status = fmt::format("too few keypoints to start ({} <= {})", n_kp, options_.init_min_keypoints);
      return r;
    }
    set_reference(frame);
    r.status = fmt::format("reference frame set ({} keypoints)", n_kp);
    return r;
  }
  if (n_kp <= options_.init_min_keypoints) {
    r.status = fmt::format("too few keypoints ({} <= {}); reference dropped", n_kp, options_.init_min_keypoints);
    reset();
    return r;
  }
  if (frame.index - reference_->index > static_cast<size_t>(options_.init_max_frames)) {
    set_reference(frame);
    r.status = fmt::format("reference older than {} frames replaced", options_.init_max_frames);
    return r;
  }
  std::vector<int> matches12;
  r.min_points = points_needed(static_cast<int>(reference_->size()));
  // The finest level first (ORB-SLAM2); the coarser ones, less noisy in the dark, when it
  // falls short of the matches a pair needs.
  const bool may_widen = max_match_level() > 0;
  const std::vector<Vec2> prev_px = may_widen ? prev_matched_px_ : std::vector<Vec2>();
  int n_matches = feature::match_for_initialization(*reference_->features, *frame.features, prev_matched_px_, matches12,
                                                    options_.init_search_window, static_cast<float>(options_.init_nn_ratio), true, 0);
  bool coarser = false;
  if (n_matches < r.min_points && may_widen) {
    prev_matched_px_ = prev_px;
    n_matches = feature::match_for_initialization(*reference_->features, *frame.features, prev_matched_px_, matches12,
                                                  options_.init_search_window, static_cast<float>(options_.init_nn_ratio), true, max_match_level());
    coarser = true;
  }
  if (n_matches < r.min_points) {
    r.status = fmt::format("too few matches with the reference ({} < {}{}); new reference", n_matches, r.min_points,
                           coarser ? ", every level" : "");
    set_reference(frame);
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
    r.status = fmt::format("{} matches{}: {}", n_matches, coarser ? " (every level)" : "", r.two_view.failure);
    r.rotation_only = r.two_view.rotation_only;
    r.R_c_ref = r.two_view.R_c2_c1_rotation;
    r.reference_index = reference_->index;
    if (r.rotation_only) return r;
    if (ambiguity_) {
      std::string why;
      if (auto resolved = resolve_ambiguity(frame, matches12, r.min_points, why)) {
        reference_.reset();
        ambiguity_.reset();
        return *resolved;
      }
      r.status += fmt::format("; frame {}'s ambiguity: {}", ambiguity_->frame_index, why);
    } else if (!r.two_view.ambiguous.empty() &&
               r.two_view.ambiguous.front().parallax_deg >= options_.two_view.min_parallax_deg) {
      // Kept for a later view to decide: the first ambiguous pair with the parallax a map needs
      // (later ones along the same direction add nothing).
      ambiguity_ = Ambiguity{frame.index, r.pairs, std::move(r.two_view.ambiguous),
                             r.two_view.model == geometry::TwoViewModel::Homography};
      r.status += "; kept for a third view";
    }
    return r;
  }
  r.ok = true;
  r.status = fmt::format("initialized from frames {} and {}{}: {} (R_H {:.2f}), {} points, parallax {:.1f} deg",
                         reference_->index, frame.index, coarser ? " (matched at every level)" : "",
                         r.two_view.model == geometry::TwoViewModel::Homography ? "homography" : "fundamental",
                         r.two_view.score_ratio_h, r.two_view.n_triangulated, r.two_view.parallax_deg);
  r.reference = *reference_;
  r.matches12 = std::move(matches12);
  reset();
  return r;
}

}  // namespace darkslam::slam
