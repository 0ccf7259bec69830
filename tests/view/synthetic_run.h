// A small run folder written by hand (what `darkslam run --out` writes, without a map), and a
// ground truth that is the same path in another world (rotated, moved, scaled), for the tests
// that need no ../shared.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "support/test_support.h"

namespace darkslam::test {

struct SyntheticRun {
  static constexpr int kFrames = 60, kUninitialized = 10, kKeyframes = 5;
  std::filesystem::path dir, gt;
};

inline std::string tum_line(double t, double x, double y, double z) {
  return fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} 0 0 0 1\n", t, x, y, z);
}

// Poses on a circle of radius 1 (y down: the circle lies in x-z), one every 1/30 s after the
// first kUninitialized frames.
inline SyntheticRun write_synthetic_run(const std::filesystem::path& dir) {
  SyntheticRun r{dir, dir / "groundtruth.txt"};
  std::string traj, kfs, states = "# timestamp state map_id\n", gt, diag = "# timestamp state exposure_dn noise_dn gain gamma keypoints inliers\n";
  for (int i = 0; i < SyntheticRun::kFrames; ++i) {
    const double t = 100.0 + i / 30.0, a = 0.1 * i;
    const bool ok = i >= SyntheticRun::kUninitialized;
    states += fmt::format("{:.6f} {} {}\n", t, ok ? "OK" : "NOT_INITIALIZED", ok ? 0 : -1);
    diag += fmt::format("{:.6f} {} {:.3f} 1.500 4.000 nan 900 {}\n", t, ok ? "OK" : "NOT_INITIALIZED", 20.0 + i, ok ? 300 : 0);
    // ground truth: z up, scaled by 2, moved
    gt += tum_line(t, 5 + 2 * std::cos(a), 3 + 2 * std::sin(a), 1.0 + 0.01 * i);
    if (!ok) continue;
    traj += tum_line(t, std::cos(a), -0.005 * i, std::sin(a));
    if ((i - SyntheticRun::kUninitialized) % 10 == 0) kfs += tum_line(t, std::cos(a), -0.005 * i, std::sin(a));
  }
  write_file(dir / "trajectory.txt", traj);
  write_file(dir / "keyframes.txt", kfs);
  write_file(dir / "states.txt", states);
  write_file(dir / "diagnostics.txt", diag);
  write_file(dir / "summary.json", R"({"dataset": "synthetic", "enhancer": "none", "frames": 60,
    "timing_ms": {"enhance": {"median": 1.0}, "extract": {"median": 5.0}, "track": {"median": 8.0},
                  "total": {"median": 14.0}}})");
  write_file(r.gt, gt);
  return r;
}

}  // namespace darkslam::test
