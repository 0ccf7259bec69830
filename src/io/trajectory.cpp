#include "io/trajectory.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "io/atomic_file.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::io {

TrajectoryFormat parse_trajectory_format(const std::string& name) {
  if (name == "tum") return TrajectoryFormat::Tum;
  if (name == "kitti") return TrajectoryFormat::Kitti;
  if (name == "euroc") return TrajectoryFormat::Euroc;
  fail("unknown trajectory format '{}' (expected tum, kitti or euroc)", name);
}

std::string to_string(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::Tum: return "tum";
    case TrajectoryFormat::Kitti: return "kitti";
    case TrajectoryFormat::Euroc: return "euroc";
  }
  return "?";
}

TrajectoryFormat detect_trajectory_format(const fs::path& file) {
  if (file.extension() == ".csv") return TrajectoryFormat::Euroc;
  LineReader reader(file);
  std::string line;
  if (!reader.next(line)) throw Error(fmt::format("{}: trajectory file is empty", file.string()));
  const size_t n = LineReader::split(line, true).size();
  if (n == 12) return TrajectoryFormat::Kitti;
  if (n == 8) return TrajectoryFormat::Tum;
  reader.fail(fmt::format("cannot tell the trajectory format: {} fields (expected 8 for TUM "
                          "'timestamp tx ty tz qx qy qz qw' or 12 for KITTI 3x4)", n));
}

namespace {

SE3 pose_from(const LineReader& reader, const Vec3& p, double qw, double qx, double qy, double qz) {
  const double norm = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (norm < 1e-6) reader.fail("quaternion has zero norm");
  if (std::fabs(norm - 1.0) > 1e-2) {
    reader.fail(fmt::format("quaternion is not unit length (|q| = {:.4f})", norm));
  }
  return SE3(Quat(qw, qx, qy, qz), p);
}

void check_increasing(const LineReader& reader, const Trajectory& traj, int64_t t_ns, bool allow_equal) {
  if (!traj.empty() && (t_ns < traj.back().t_ns || (t_ns == traj.back().t_ns && !allow_equal))) {
    reader.fail(fmt::format("timestamp {} does not increase (previous {})", format_seconds(t_ns),
                            format_seconds(traj.back().t_ns)));
  }
}

bool is_nan_text(std::string_view field) {
  if (!field.empty() && (field.front() == '-' || field.front() == '+')) field.remove_prefix(1);
  return field.size() == 3 && (field[0] == 'n' || field[0] == 'N') && (field[1] == 'a' || field[1] == 'A') &&
         (field[2] == 'n' || field[2] == 'N');
}

}  // namespace

Trajectory read_trajectory(const fs::path& file, TrajectoryFormat format,
                           const std::vector<int64_t>* kitti_times_ns) {
  TrajectoryReadOptions options;
  options.kitti_times_ns = kitti_times_ns;
  return read_trajectory(file, format, options);
}

Trajectory read_trajectory(const fs::path& file, TrajectoryFormat format, const TrajectoryReadOptions& options,
                           TrajectoryReadInfo* info) {
  const std::vector<int64_t>* kitti_times_ns = options.kitti_times_ns;
  LineReader reader(file);
  Trajectory traj;
  std::string line;
  size_t kitti_line = 0;  // KITTI poses read so far, skipped ones included
  if (info) *info = {};
  while (reader.next(line)) {
    const auto f = LineReader::split(line, format == TrajectoryFormat::Euroc);
    if (options.skip_nan_poses) {
      const size_t first_pose_field = format == TrajectoryFormat::Kitti ? 0 : 1;
      bool has_nan = false;
      for (size_t i = first_pose_field; i < f.size(); ++i) has_nan = has_nan || is_nan_text(f[i]);
      if (has_nan) {
        if (info) ++info->nan_poses_skipped;
        if (format == TrajectoryFormat::Kitti) ++kitti_line;
        continue;
      }
    }
    StampedPose sp;
    if (format == TrajectoryFormat::Tum) {
      if (f.size() != 8) {
        reader.fail(fmt::format("expected 8 fields 'timestamp tx ty tz qx qy qz qw', got {}", f.size()));
      }
      sp.t_ns = reader.to_seconds_ns(f[0], "timestamp");
      const Vec3 p(reader.to_double(f[1], "tx"), reader.to_double(f[2], "ty"), reader.to_double(f[3], "tz"));
      sp.T_w_c = pose_from(reader, p, reader.to_double(f[7], "qw"), reader.to_double(f[4], "qx"),
                           reader.to_double(f[5], "qy"), reader.to_double(f[6], "qz"));
    } else if (format == TrajectoryFormat::Euroc) {
      if (f.size() < 8) {
        reader.fail(fmt::format("expected at least 8 fields 'timestamp[ns],px,py,pz,qw,qx,qy,qz', got {}",
                                f.size()));
      }
      sp.t_ns = reader.to_int64(f[0], "timestamp [ns]");
      const Vec3 p(reader.to_double(f[1], "p_x"), reader.to_double(f[2], "p_y"), reader.to_double(f[3], "p_z"));
      sp.T_w_c = pose_from(reader, p, reader.to_double(f[4], "q_w"), reader.to_double(f[5], "q_x"),
                           reader.to_double(f[6], "q_y"), reader.to_double(f[7], "q_z"));
    } else {
      if (f.size() != 12) reader.fail(fmt::format("expected 12 fields (3x4 row-major pose), got {}", f.size()));
      Mat34 m;
      for (int i = 0; i < 12; ++i) m(i / 4, i % 4) = reader.to_double(f[static_cast<size_t>(i)], "pose entry");
      const Mat33 R = m.leftCols<3>();
      if ((R * R.transpose() - Mat33::Identity()).norm() > 1e-2 || R.determinant() < 0) {
        reader.fail("rotation block is not a rotation matrix");
      }
      const size_t i = kitti_line++;
      if (kitti_times_ns) {
        if (i >= kitti_times_ns->size()) {
          reader.fail(fmt::format("more poses than timestamps ({})", kitti_times_ns->size()));
        }
        sp.t_ns = (*kitti_times_ns)[i];
      } else {
        sp.t_ns = static_cast<int64_t>(i) * 1'000'000'000;
      }
      sp.T_w_c = SE3::from_matrix(m);
    }
    check_increasing(reader, traj, sp.t_ns, options.allow_equal_timestamps);
    traj.push_back(sp);
  }
  return traj;
}

Trajectory read_trajectory(const fs::path& file) {
  return read_trajectory(file, detect_trajectory_format(file));
}

std::string format_trajectory(const Trajectory& trajectory, TrajectoryFormat format) {
  std::string out;
  out.reserve(trajectory.size() * 100);
  if (format == TrajectoryFormat::Tum) out += "# timestamp tx ty tz qx qy qz qw\n";
  if (format == TrajectoryFormat::Euroc) out += "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []\n";
  for (const auto& sp : trajectory) {
    const Quat& q = sp.T_w_c.quat();
    const Vec3& t = sp.T_w_c.translation();
    switch (format) {
      case TrajectoryFormat::Tum:
        out += fmt::format("{} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g}\n", format_seconds(sp.t_ns),
                           t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
        break;
      case TrajectoryFormat::Euroc:
        out += fmt::format("{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", sp.t_ns, t.x(), t.y(), t.z(),
                           q.w(), q.x(), q.y(), q.z());
        break;
      case TrajectoryFormat::Kitti: {
        const Mat34 m = sp.T_w_c.matrix3x4();
        for (int i = 0; i < 12; ++i) out += fmt::format("{:.9g}{}", m(i / 4, i % 4), i == 11 ? '\n' : ' ');
        break;
      }
    }
  }
  return out;
}

void write_trajectory(const fs::path& file, const Trajectory& trajectory, TrajectoryFormat format) {
  write_text_atomic(file, format_trajectory(trajectory, format));
}

std::optional<size_t> nearest_pose(const Trajectory& trajectory, int64_t t_ns, int64_t max_diff_ns) {
  if (trajectory.empty()) return std::nullopt;
  const auto it = std::lower_bound(trajectory.begin(), trajectory.end(), t_ns,
                                   [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
  size_t best = static_cast<size_t>(std::distance(trajectory.begin(), it));
  if (best == trajectory.size()) --best;
  if (best > 0 && std::llabs(trajectory[best - 1].t_ns - t_ns) <= std::llabs(trajectory[best].t_ns - t_ns)) {
    --best;
  }
  if (std::llabs(trajectory[best].t_ns - t_ns) > max_diff_ns) return std::nullopt;
  return best;
}

}  // namespace darkslam::io
