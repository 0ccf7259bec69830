// Scoring one finished run in-process with the eval library: CR, CR-T, ATE RMSE over the whole
// run (Sim(3) with the sequence's rotation source) and C-ATE over the correct poses, from
// trajectory.txt; tracked fraction, time to initialize, losses and maps from states.txt; ms
// per frame from summary.json.
#pragma once

#include <filesystem>
#include <optional>

#include "bench/data.h"
#include "bench/records.h"
#include "eval/evaluate.h"
#include "io/trajectory.h"

namespace darkslam::bench {

// The sequence's scoring as EvalOptions (nearest association within 0.02 s, Sim(3), the
// frame span when crop_to_frames).
eval::EvalOptions eval_options(const PreparedSequence& sequence);

// Fills the outcome fields of `record` for a run that ended with `child` (not Interrupted) and
// wrote its outputs into `run_dir`. A run with fewer than 3 poses gets CR 0 and no ATE; a run
// that failed or crashed keeps CR and ATE empty (the report counts its CR as 0). Never throws
// for bad run outputs: what could not be read is said in record.note.
void score_run(const std::filesystem::path& run_dir, const PreparedSequence& sequence, const ChildResult& child,
               RunRecord& record);

// What the report needs to draw a run: its trajectory and evaluation; none below 3 poses or
// when the evaluation fails.
struct ScoredTrajectory {
  io::Trajectory est;
  eval::EvalResult result;
};
std::optional<ScoredTrajectory> evaluate_run(const std::filesystem::path& run_dir, const PreparedSequence& sequence);

}  // namespace darkslam::bench
