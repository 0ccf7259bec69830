// `darkslam eval` on files: reads an estimate and its ground truth (any supported format), crops
// to the frames of the sequence when given, scores them and, with a states.txt, summarizes
// tracking. Shared by the CLI and the library (darkslam::evaluate), so both report the same.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "eval/evaluate.h"
#include "eval/tracking_states.h"

namespace darkslam::eval {

struct EvalFiles {
  std::string est, gt;  // trajectories
  std::string frames;   // file of the sequence's frame timestamps (optional)
  std::string dataset;  // dataset spec whose frames span the evaluation (optional)
  std::string format;   // trajectory format (empty: detected)
  std::string states;   // states.txt of the run (optional)
};

struct EvalFileResult {
  io::Trajectory est, gt;
  size_t est_nan = 0, gt_nan = 0;  // NaN poses skipped
  EvalOptions options;  // those given, with the frame span of `frames` or `dataset`
  EvalResult result;
  std::optional<TrackingSummary> tracking;
  nlohmann::ordered_json json;  // what `darkslam eval --json` writes
};

EvalFileResult evaluate_files(const EvalFiles& files, const EvalOptions& options);

}  // namespace darkslam::eval
