// Pairing an estimated trajectory with ground truth in time.
//
// Three conventions, each matching a tool researchers already use:
// - nearest: for every estimate, the nearest ground-truth sample within max_diff.
// - evo:     evo's associate_trajectories: for every stamp of the shorter trajectory, the nearest
//            stamp of the longer one within max_diff (a stamp of the longer one may be used twice;
//            ties go to the earlier stamp, as numpy.argmin).
// - interp:  OpenLORIS-Scene's associate_with_interpolation: ground truth interpolated at every
//            estimate time (linear in position, slerp in rotation) when both bracketing samples
//            lie strictly within max_gap of it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/types.h"
#include "io/trajectory.h"

namespace darkslam::eval {

enum class AssocMode { Nearest, Evo, Interp };
AssocMode parse_assoc_mode(const std::string& name);  // "nearest", "evo", "interp"
std::string to_string(AssocMode mode);

// Matched pairs in time order: estimate pose i goes with ground-truth pose T_w_c_gt[i].
struct Association {
  std::vector<int64_t> t_ns;       // time of the pair (the estimate's, or the shorter side's for evo)
  std::vector<size_t> est_index;   // index into the estimated trajectory
  std::vector<SE3> T_w_c_est;
  std::vector<SE3> T_w_c_gt;       // a ground-truth sample, or interpolated
  size_t size() const { return t_ns.size(); }
  bool empty() const { return t_ns.empty(); }
};

struct AssocOptions {
  AssocMode mode = AssocMode::Nearest;
  double max_diff_s = 0.02;  // nearest, evo
  double max_gap_s = 0.5;    // interp: both bracketing samples within this
};

// Both trajectories sorted by time (ground truth may repeat a timestamp).
// An empty result is not an error here; callers decide.
Association associate(const io::Trajectory& est, const io::Trajectory& gt, const AssocOptions& options);

// Ground truth interpolated at t_ns between the samples around it (linear / slerp), or false when
// t_ns lies outside gt or a bracketing sample is max_gap_ns or farther away.
bool interpolate_pose(const io::Trajectory& gt, int64_t t_ns, int64_t max_gap_ns, SE3& T_w_c);

}  // namespace darkslam::eval
