// darkslam eval: scores an estimated trajectory (ours or any other system's) against ground
// truth: ATE, AOE, RPE, Correct Rate (see src/eval/evaluate.h and README "darkslam eval").
#include <fmt/format.h>

#include <cstdio>
#include <optional>

#include "command.h"
#include "common/error.h"
#include "eval/evaluate.h"
#include "eval/evaluate_files.h"
#include "eval/plot.h"
#include "eval/report.h"
#include "eval/tracking_states.h"
#include "io/state_log.h"
#include "io/atomic_file.h"

namespace fs = std::filesystem;

namespace {

struct EvalArgs {
  std::string gt, est, frames, dataset, format, states, json, plot;
  std::string align = "sim3", rot_from = "positions", assoc = "nearest", delta_unit = "frames";
  size_t align_first = 0;
  double max_diff = 0.02, interp_gap = 0.5, delta = 1.0;
  double ate_threshold = 0.10, aoe_threshold = 10.0, max_pose_interval = 1.0;
};

int run_eval(const EvalArgs& a) {
  using namespace darkslam;
  eval::EvalOptions o;
  o.assoc.mode = eval::parse_assoc_mode(a.assoc);
  o.assoc.max_diff_s = a.max_diff;
  o.assoc.max_gap_s = a.interp_gap;
  o.cr_max_gap_s = a.interp_gap;
  o.align.mode = eval::parse_align_mode(a.align);
  o.align.rotation = eval::parse_rotation_source(a.rot_from);
  o.align.first_n = a.align_first;
  o.rpe.delta = a.delta;
  o.rpe.unit = eval::parse_delta_unit(a.delta_unit);
  o.cr.ate_threshold_m = a.ate_threshold;
  o.cr.aoe_threshold_deg = a.aoe_threshold;
  o.cr.max_pose_interval_s = a.max_pose_interval;

  eval::EvalFiles files{a.est, a.gt, a.frames, a.dataset, a.format, a.states};
  const eval::EvalFileResult f = eval::evaluate_files(files, o);
  const eval::EvalResult& r = f.result;
  o = f.options;
  std::printf("estimate:     %s%s\nground truth: %s%s\n", a.est.c_str(),
              f.est_nan ? fmt::format(" ({} NaN poses skipped)", f.est_nan).c_str() : "", a.gt.c_str(),
              f.gt_nan ? fmt::format(" ({} NaN poses skipped)", f.gt_nan).c_str() : "");
  std::fputs(eval::format_table(r, o).c_str(), stdout);
  if (f.tracking) std::fputs(eval::format_tracking(*f.tracking).c_str(), stdout);
  const nlohmann::ordered_json& json = f.json;

  if (!a.json.empty()) {
    io::write_text_atomic(a.json, json.dump(2) + "\n");
    std::printf("wrote %s\n", a.json.c_str());
  }
  if (!a.plot.empty()) {
    const std::string title = fmt::format("{}: ATE RMSE {:.4f} m, CR {:.3f}", fs::path(a.est).filename().string(),
                                          r.ate_m.rmse, r.cr.cr);
    eval::write_plot(a.plot, eval::plot_input(f.est, f.gt, r, o, title));
    std::printf("wrote %s\n", a.plot.c_str());
  }
  std::fflush(stdout);
  return 0;
}

darkslam::app::RunFn setup(CLI::App& sub) {
  auto a = std::make_shared<EvalArgs>();
  sub.add_option("--gt", a->gt, "Ground-truth trajectory (TUM, KITTI or EuRoC; NaN poses skipped)")->required();
  sub.add_option("--est", a->est, "Estimated trajectory to score (any system's output)")->required();
  auto* frames = sub.add_option("--frames", a->frames,
                                "Frame timestamps (rgb.txt, times.txt: first field in seconds); ground truth outside "
                                "their span is ignored, KITTI files take their timestamps from them");
  sub.add_option("--dataset", a->dataset, "Dataset spec whose frames give the time span (instead of --frames)")
      ->excludes(frames);
  sub.add_option("--format", a->format, "Format of both trajectory files (default: detected per file)")
      ->check(CLI::IsMember({"tum", "kitti", "euroc"}));
  sub.add_option("--align", a->align, "Alignment: sim3 (monocular), se3, scale, none")
      ->check(CLI::IsMember({"sim3", "se3", "scale", "none"}))
      ->capture_default_str();
  sub.add_option("--align-first", a->align_first, "Fit the alignment on the first N matched poses only (0: all)")
      ->capture_default_str();
  sub.add_option("--rot-from", a->rot_from,
                 "Alignment rotation from positions (Umeyama) or orientations (chordal mean of R_gt R_est^T; for "
                 "rotation-dominant sequences)")
      ->check(CLI::IsMember({"positions", "orientations"}))
      ->capture_default_str();
  sub.add_option("--assoc", a->assoc,
                 "Association for ATE/AOE/RPE: nearest (per estimate), evo (per stamp of the shorter trajectory), "
                 "interp (ground truth interpolated at each estimate)")
      ->check(CLI::IsMember({"nearest", "evo", "interp"}))
      ->capture_default_str();
  sub.add_option("--max-diff", a->max_diff, "Largest time difference for nearest/evo association (s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub.add_option("--interp-gap", a->interp_gap,
                 "Interpolation (interp association and CR): both neighbouring ground-truth samples within this (s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub.add_option("--delta", a->delta, "RPE step, in --delta-unit")->check(CLI::PositiveNumber)->capture_default_str();
  sub.add_option("--delta-unit", a->delta_unit, "RPE step unit: frames (matched poses) or seconds")
      ->check(CLI::IsMember({"frames", "seconds"}))
      ->capture_default_str();
  sub.add_option("--ate-threshold", a->ate_threshold, "CR: a pose is correct with ATE at most this (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub.add_option("--aoe-threshold", a->aoe_threshold, "CR: ... and orientation error at most this (deg)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub.add_option("--max-pose-interval", a->max_pose_interval, "CR: most time one correct pose can earn (s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub.add_option("--states", a->states,
                 "The run's per-frame state log (states.txt): adds initialization time, losses and maps");
  sub.add_option("--json", a->json, "Write the results as JSON to this file");
  sub.add_option("--plot", a->plot, "Write a PNG: top view of estimate and ground truth, errors over time (gnuplot)");
  return [a] { return run_eval(*a); };
}

darkslam::app::Registration reg{"eval", "Score a trajectory against ground truth: ATE, AOE, RPE, Correct Rate", setup};

}  // namespace
