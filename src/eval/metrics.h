// Absolute and relative pose errors of an aligned estimate (evo's APE and RPE conventions).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "eval/alignment.h"
#include "eval/association.h"

namespace darkslam::eval {

// Statistics of a sample of errors as evo reports them (std is the population std, median
// numpy's). Only filled from a non-empty sample.
struct ErrorStats {
  size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  double sse = 0.0;  // sum of squares
};
// Throws darkslam::Error naming `what` for an empty sample.
ErrorStats error_stats(const std::vector<double>& values, const std::string& what);

// Per matched pair, after applying S_gt_est to the estimate: the translation error
// |p_gt - p_est| (m) and the orientation error, the angle of R_gtᵀ·R_est (degrees).
struct PoseErrors {
  std::vector<int64_t> t_ns;
  std::vector<double> trans_m;
  std::vector<double> rot_deg;
  size_t size() const { return t_ns.size(); }
};
PoseErrors absolute_errors(const Association& pairs, const Sim3& S_gt_est);

enum class DeltaUnit { Frames, Seconds };
DeltaUnit parse_delta_unit(const std::string& name);  // "frames" ("f"), "seconds" ("s")
std::string to_string(DeltaUnit unit);

struct RpeOptions {
  double delta = 1.0;
  DeltaUnit unit = DeltaUnit::Frames;
};

struct RpeResult {
  double delta = 1.0;
  DeltaUnit unit = DeltaUnit::Frames;
  size_t pairs = 0;
  ErrorStats trans_m;
  ErrorStats rot_deg;
};

// Index pairs (i, j) over the matched poses, in evo's non-overlapping convention: frames:
// (0, d), (d, 2d), ...; seconds: from i, j is the first pose at least delta later, then i = j.
std::vector<std::pair<size_t, size_t>> rpe_pairs(const std::vector<int64_t>& t_ns, const RpeOptions& options);

// Error of the relative motion, E = (Q_i⁻¹·Q_j)⁻¹·(P_i⁻¹·P_j) with Q ground truth and P the
// aligned estimate: its translation norm (m) and rotation angle (degrees).
// Throws darkslam::Error when there is no pair (delta longer than the trajectory).
RpeResult relative_errors(const Association& pairs, const Sim3& S_gt_est, const RpeOptions& options);

}  // namespace darkslam::eval
