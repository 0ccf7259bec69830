// One row of the benchmark per SLAM run and per matching experiment, as stored in each run's
// folder (result.json, written atomically once the run is scored) and in results.json/csv.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/process_pool.h"

namespace darkslam::bench {

enum class RunStatus {
  Ok,       // exited 0 and wrote its summary
  Failed,   // non-zero exit, missing outputs, or could not be started
  Crashed,  // killed by a signal (SIGSEGV, SIGABRT, ...)
  Timeout,  // killed after its time limit
};
std::string to_string(RunStatus status);   // "ok", "failed", "crashed", "timeout"
RunStatus parse_run_status(const std::string& text);  // Error for anything else
// The status of a child that ended (not Interrupted: such a run has no record).
RunStatus run_status_of(const ChildResult& child);

struct StageTimes {  // ms per frame, medians over the run's frames (summary.json "timing_ms")
  std::optional<double> enhance, extract, track, total;
};

struct RunRecord {
  // Identity
  std::string sequence, group, level, enhancer;
  size_t run = 0;     // 1-based
  uint64_t seed = 0;  // --seed of darkslam run
  std::filesystem::path folder;  // relative to the bench's output folder
  std::vector<std::string> command;  // arguments after the executable, but --out (resume checks it)
  // How it ended
  RunStatus status = RunStatus::Failed;
  std::optional<int> exit_code;
  std::optional<int> signal;
  std::string detail;  // "exit 1", "killed by SIGSEGV (...)", "timed out after ..."
  double wall_s = 0.0;
  // From states.txt and summary.json
  std::optional<size_t> frames, frames_tracked;
  std::optional<double> tracked_fraction;
  std::optional<double> init_time_s;  // first OK frame minus the first frame
  std::optional<size_t> losses, maps;
  std::optional<double> duration_s, untracked_end_s;  // the run's frames; after its last OK frame
  StageTimes ms;
  // Evaluation
  size_t est_poses = 0;
  std::optional<double> cr, cr_t;      // none only without ground truth (or for a failed run)
  std::optional<double> ate_rmse_m;    // Sim(3) over the whole run; none below 3 poses
  std::optional<double> c_ate_rmse_m;  // over the correct poses; none when none is correct
  std::optional<double> scale;
  std::string note;                    // why a score is missing or zero
  std::string failure;                 // failure_class(*this); empty for a correct run
};

// A run counts as failed when its CR is below this (issue 18's floor for a single run).
inline constexpr double kFailureCr = 0.90;
// Why a run failed, in the first class that fits: "crashed", "timed out" or "run failed" (its
// status), "never initialized" (no OK frame, or the first after half the run), "lost for good"
// (no OK frame in the last 10% of the run), "lost, new map" (tracking went on in a second map,
// which one alignment of the whole run cannot fit), "bad scale" (the alignment's scale not positive),
// "tracked but inaccurate" (the rest below kFailureCr); empty for a run with CR >= kFailureCr or
// without ground truth.
std::string failure_class(const RunRecord& r);
// The classes in report order.
const std::vector<std::string>& failure_classes();

nlohmann::ordered_json to_json(const RunRecord& r);
// Error naming the missing or malformed field.
RunRecord run_record_from_json(const nlohmann::json& j);

struct MatchRecord {
  std::string sequence, enhancer;
  std::filesystem::path folder;
  std::vector<std::string> command;
  RunStatus status = RunStatus::Failed;
  std::string detail;
  double wall_s = 0.0;
  std::string extractor;
  size_t step = 1, pairs = 0;
  std::optional<double> mean_inliers, mean_matches, mean_keypoints;
};

nlohmann::ordered_json to_json(const MatchRecord& r);
MatchRecord match_record_from_json(const nlohmann::json& j);

// results.csv: one row per run with the columns of RunRecord (empty cells for missing values).
std::string runs_csv(const std::vector<RunRecord>& runs);
std::string matches_csv(const std::vector<MatchRecord>& matches);

}  // namespace darkslam::bench
