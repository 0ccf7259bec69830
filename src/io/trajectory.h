// Stamped camera trajectories and their file formats.
//
// TUM:   "timestamp tx ty tz qx qy qz qw" (seconds, T_w_c), '#' comments.
// KITTI: 12 numbers per line, the top 3x4 of T_w_c row-major; no timestamps in the file, they
//        come from the sequence's times.txt (or are the line index in seconds when absent).
// EuRoC: CSV "#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z[,...]"; extra columns are ignored.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/types.h"

namespace darkslam::io {

struct StampedPose {
  int64_t t_ns = 0;
  SE3 T_w_c;
  double t_s() const { return static_cast<double>(t_ns) * 1e-9; }
};

using Trajectory = std::vector<StampedPose>;

enum class TrajectoryFormat { Tum, Kitti, Euroc };

TrajectoryFormat parse_trajectory_format(const std::string& name);  // "tum", "kitti", "euroc"
std::string to_string(TrajectoryFormat format);
// From the extension (.csv: EuRoC) or the first content line (12 fields: KITTI, 8: TUM).
TrajectoryFormat detect_trajectory_format(const std::filesystem::path& file);

// Throws ParseError (file:line) on malformed lines and on timestamps that do not increase.
// `kitti_times_ns` gives the timestamps of a KITTI file (must match its line count).
Trajectory read_trajectory(const std::filesystem::path& file, TrajectoryFormat format,
                           const std::vector<int64_t>* kitti_times_ns = nullptr);
Trajectory read_trajectory(const std::filesystem::path& file);  // detected format

// Reading other systems' outputs and real ground truth, which break the strict rules above.
struct TrajectoryReadOptions {
  const std::vector<int64_t>* kitti_times_ns = nullptr;
  // Skip lines whose pose fields contain "nan" (how some systems mark frames without a pose)
  // instead of failing; a skipped KITTI line still uses up its timestamp.
  bool skip_nan_poses = false;
  // Accept a timestamp equal to the previous one (real ground truth has a few, e.g. TUM
  // fr2/desk); timestamps still must not decrease.
  bool allow_equal_timestamps = false;
};
struct TrajectoryReadInfo {
  size_t nan_poses_skipped = 0;
};
Trajectory read_trajectory(const std::filesystem::path& file, TrajectoryFormat format,
                           const TrajectoryReadOptions& options, TrajectoryReadInfo* info = nullptr);

// Written atomically (temporary name, then rename).
void write_trajectory(const std::filesystem::path& file, const Trajectory& trajectory,
                      TrajectoryFormat format);
std::string format_trajectory(const Trajectory& trajectory, TrajectoryFormat format);

// Index of the pose nearest in time to t_ns within max_diff_ns; nullopt if none.
// `trajectory` must be sorted by time.
std::optional<size_t> nearest_pose(const Trajectory& trajectory, int64_t t_ns, int64_t max_diff_ns);

}  // namespace darkslam::io
