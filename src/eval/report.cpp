#include "eval/report.h"

#include <fmt/format.h>

namespace darkslam::eval {

namespace {

nlohmann::ordered_json stats_json(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std}, {"min", s.min}, {"max", s.max}};
}

nlohmann::ordered_json optional_json(const std::optional<double>& v) { return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(); }

std::string stats_row(const char* name, const ErrorStats& s, double factor) {
  return fmt::format("{:<22} {:>10.4f} {:>10.4f} {:>10.4f} {:>10.4f} {:>10.4f} {:>10.4f}\n", name, s.rmse * factor,
                     s.mean * factor, s.median * factor, s.std * factor, s.min * factor, s.max * factor);
}

}  // namespace

nlohmann::ordered_json to_json(const EvalResult& r, const EvalOptions& o) {
  nlohmann::ordered_json j;
  j["matched"] = r.matched;
  j["scale"] = r.alignment.s;
  j["ate"] = stats_json(r.ate_m);
  j["aoe_deg"] = stats_json(r.aoe_deg);
  j["rpe"] = {{"delta", r.rpe.delta},
              {"unit", to_string(r.rpe.unit)},
              {"pairs", r.rpe.pairs},
              {"trans_m", stats_json(r.rpe.trans_m)},
              {"rot_deg", stats_json(r.rpe.rot_deg)}};
  j["cr"] = r.cr.cr;
  j["cr_t"] = r.cr.cr_t;
  j["c_ate_rmse"] = optional_json(r.cr.c_ate_rmse_m);
  // Context, so a JSON file records how its numbers were made.
  j["est_poses"] = r.est_poses;
  j["gt_poses"] = r.gt_poses;
  j["align"] = to_string(o.align.mode);
  j["rot_from"] = to_string(o.align.rotation);
  j["align_first_n"] = o.align.first_n;
  j["assoc"] = to_string(o.assoc.mode);
  j["max_diff_s"] = o.assoc.max_diff_s;
  j["correct_rate"] = {{"ate_threshold_m", o.cr.ate_threshold_m},
                       {"aoe_threshold_deg", o.cr.aoe_threshold_deg},
                       {"max_pose_interval_s", o.cr.max_pose_interval_s},
                       {"matched", r.cr_matched},
                       {"correct", r.cr.correct},
                       {"correct_time_s", r.cr.correct_time_s},
                       {"scale", r.cr_alignment.s},
                       {"c_aoe_rmse_deg", optional_json(r.cr.c_aoe_rmse_deg)}};
  return j;
}

std::string format_table(const EvalResult& r, const EvalOptions& o) {
  std::string out;
  out += fmt::format("poses: estimate {}, ground truth {}{}; matched {} ({}{})\n", r.est_poses, r.gt_poses,
                     r.gt_dropped > 0 ? fmt::format(" ({} outside the frames' span dropped)", r.gt_dropped) : "",
                     r.matched, to_string(o.assoc.mode),
                     o.assoc.mode == AssocMode::Interp ? fmt::format(", bracket {} s", o.assoc.max_gap_s)
                                                       : fmt::format(", max diff {} s", o.assoc.max_diff_s));
  out += fmt::format("alignment: {} (rotation from {}{}), scale {:.6f}\n", to_string(o.align.mode),
                     to_string(o.align.rotation),
                     o.align.first_n > 0 ? fmt::format(", first {} poses", o.align.first_n) : "", r.alignment.s);
  out += fmt::format("{:<22} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}\n", "", "rmse", "mean", "median", "std",
                     "min", "max");
  out += stats_row("ATE (m)", r.ate_m, 1.0);
  out += stats_row("AOE (deg)", r.aoe_deg, 1.0);
  const std::string unit = r.rpe.unit == DeltaUnit::Frames ? "f" : "s";
  out += stats_row(fmt::format("RPE trans (m/{}{})", r.rpe.delta, unit).c_str(), r.rpe.trans_m, 1.0);
  out += stats_row(fmt::format("RPE rot (deg/{}{})", r.rpe.delta, unit).c_str(), r.rpe.rot_deg, 1.0);
  out += fmt::format("correct rate (t = {} m, o = {} deg, max interval {} s; {} of {} poses correct):\n",
                     o.cr.ate_threshold_m, o.cr.aoe_threshold_deg, o.cr.max_pose_interval_s, r.cr.correct,
                     r.cr_matched);
  out += fmt::format("  CR {:.4f}   CR-T {:.4f}   C-ATE RMSE {}   correct time {:.3f} s of {:.3f} s\n", r.cr.cr,
                     r.cr.cr_t, r.cr.c_ate_rmse_m ? fmt::format("{:.4f} m", *r.cr.c_ate_rmse_m) : "n/a",
                     r.cr.correct_time_s, r.cr.cr_span_s);
  return out;
}

}  // namespace darkslam::eval
