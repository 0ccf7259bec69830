#include "bench/score.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "eval/alignment.h"
#include "eval/tracking_states.h"
#include "io/state_log.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::bench {

namespace {

void add_note(RunRecord& r, const std::string& note) { r.note += (r.note.empty() ? "" : "; ") + note; }

std::optional<double> timing_median(const nlohmann::json& summary, const char* stage) {
  const auto timing = summary.find("timing_ms");
  if (timing == summary.end() || !timing->contains(stage)) return std::nullopt;
  const auto& s = (*timing)[stage];
  if (!s.contains("median") || !s["median"].is_number() || s.value("count", 0) == 0) return std::nullopt;
  return s["median"].get<double>();
}

}  // namespace

eval::EvalOptions eval_options(const PreparedSequence& p) {
  eval::EvalOptions o;
  o.align.mode = eval::AlignMode::Sim3;
  o.align.rotation = p.sequence.scoring.rot_from;
  o.cr.ate_threshold_m = p.sequence.scoring.ate_threshold_m;
  o.cr.aoe_threshold_deg = p.sequence.scoring.aoe_threshold_deg;
  o.cr.max_pose_interval_s = p.sequence.scoring.max_pose_interval_s;
  if (p.sequence.scoring.crop_to_frames && !p.frame_times_ns.empty()) {
    o.frames = eval::TimeSpan{p.frame_times_ns.front(), p.frame_times_ns.back()};
  }
  return o;
}

namespace {

void score_outputs(const fs::path& run_dir, const PreparedSequence& seq, const ChildResult& child, RunRecord& r) {
  r.status = run_status_of(child);
  r.detail = describe(child);
  r.wall_s = child.wall_s;
  r.exit_code = child.status == ChildStatus::Exited ? std::optional<int>(child.exit_code) : std::nullopt;
  r.signal = child.status == ChildStatus::Signaled ? std::optional<int>(child.signal) : std::nullopt;

  // The per-frame outputs exist only for a run that finished; read whatever is there.
  const fs::path summary_file = run_dir / "summary.json";
  if (fs::exists(summary_file)) {
    try {
      const auto summary = nlohmann::json::parse(io::read_file(summary_file));
      r.frames = summary.at("frames").get<size_t>();
      r.frames_tracked = summary.at("frames_tracked").get<size_t>();
      r.tracked_fraction = summary.at("tracked_fraction").get<double>();
      r.maps = summary.at("maps").get<size_t>();
      r.ms.enhance = timing_median(summary, "enhance");
      r.ms.extract = timing_median(summary, "extract");
      r.ms.track = timing_median(summary, "track");
      r.ms.total = timing_median(summary, "total");
    } catch (const std::exception& e) {
      add_note(r, fmt::format("summary.json unreadable: {}", e.what()));
    }
  } else if (r.status == RunStatus::Ok) {
    r.status = RunStatus::Failed;
    add_note(r, "exit 0 but no summary.json");
  }
  if (fs::exists(run_dir / "states.txt")) {
    try {
      const auto t = eval::summarize_states(io::read_state_log(run_dir / "states.txt"));
      r.frames = t.frames;
      r.frames_tracked = t.ok;
      r.tracked_fraction = t.frames ? static_cast<double>(t.ok) / static_cast<double>(t.frames) : 0.0;
      r.init_time_s = t.init_time_s;
      r.losses = t.losses;
      r.maps = t.maps;
      r.duration_s = t.duration_s;
      r.untracked_end_s = t.untracked_end_s;
    } catch (const Error& e) {
      add_note(r, fmt::format("states.txt unreadable: {}", e.what()));
    }
  }
  if (r.status != RunStatus::Ok) return;

  io::Trajectory est;
  try {
    est = eval::read_trajectory_for_eval(run_dir / "trajectory.txt", io::TrajectoryFormat::Tum, false);
  } catch (const Error& e) {
    r.status = RunStatus::Failed;
    add_note(r, fmt::format("trajectory.txt unreadable: {}", e.what()));
    return;
  }
  r.est_poses = est.size();
  if (!seq.ground_truth || seq.ground_truth->empty()) {
    add_note(r, "no ground truth: not scored");
    return;
  }
  if (est.size() < 3) {
    r.cr = r.cr_t = 0.0;
    add_note(r, fmt::format("{} poses: CR 0, no ATE", est.size()));
    return;
  }
  try {
    const eval::EvalResult e = eval::evaluate(est, *seq.ground_truth, eval_options(seq));
    r.cr = e.cr.cr;
    r.cr_t = e.cr.cr_t;
    r.ate_rmse_m = e.ate_m.rmse;
    r.c_ate_rmse_m = e.cr.c_ate_rmse_m;
    r.scale = e.alignment.s;
  } catch (const eval::NegativeScale& e) {
    // A mirrored map: its scale is recorded, so that the run is classed "bad scale".
    r.cr = r.cr_t = 0.0;
    r.scale = e.scale();
    add_note(r, fmt::format("not evaluable, CR 0: {}", e.what()));
  } catch (const Error& e) {
    // Too few poses matched in time, or geometry the alignment cannot fit: nothing correct.
    r.cr = r.cr_t = 0.0;
    add_note(r, fmt::format("not evaluable, CR 0: {}", e.what()));
  }
}

}  // namespace

void score_run(const fs::path& run_dir, const PreparedSequence& seq, const ChildResult& child, RunRecord& r) {
  score_outputs(run_dir, seq, child, r);
  r.failure = failure_class(r);
}

std::optional<ScoredTrajectory> evaluate_run(const fs::path& run_dir, const PreparedSequence& seq) {
  if (!seq.ground_truth || !fs::exists(run_dir / "trajectory.txt")) return std::nullopt;
  try {
    ScoredTrajectory s;
    s.est = eval::read_trajectory_for_eval(run_dir / "trajectory.txt", io::TrajectoryFormat::Tum, false);
    if (s.est.size() < 3) return std::nullopt;
    s.result = eval::evaluate(s.est, *seq.ground_truth, eval_options(seq));
    return s;
  } catch (const Error&) {
    return std::nullopt;
  }
}

}  // namespace darkslam::bench
