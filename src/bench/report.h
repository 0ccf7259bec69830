// Aggregation of the benchmark's records and the files made from them: results.json,
// results.csv, matching.csv and report.md (the paper's Table I layout and per-level CR / ATE
// tables: medians and min-max over runs).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/records.h"

namespace darkslam::bench {

struct Range {
  double median = 0.0, min = 0.0, max = 0.0;
  size_t n = 0;
};
// Median (numpy's: the mean of the two middle values for an even count), min and max; none for
// an empty sample.
std::optional<Range> range_of(const std::vector<double>& values);

// The runs of one (sequence, enhancer).
struct Cell {
  std::string sequence, enhancer;
  size_t runs = 0, ok = 0, failed = 0, crashed = 0, timeout = 0;
  std::optional<Range> cr, cr_t;  // a run that did not finish cleanly counts 0; runs without ground truth are left out
  std::optional<Range> ate_m, c_ate_m, tracked, init_s;  // over the runs that have the value
  std::optional<double> ms_enhance, ms_extract, ms_track, ms_total;  // median over the runs' medians
  std::map<std::string, size_t> failures;  // runs per failure_class (records.h), failed runs only
  std::optional<size_t> median_run;  // index into the records of the run with the median CR
                                     // (ties: lower ATE) among those with an ATE
};

// One cell per (sequence, enhancer), sequences outer, in the orders given (cells without
// records have runs = 0).
std::vector<Cell> aggregate(const std::vector<RunRecord>& records, const std::vector<std::string>& sequences,
                            const std::vector<std::string>& enhancers);

struct SequenceInfo {
  std::string name, group, level, dataset, scoring;
  size_t frames = 0;
  std::string ground_truth_file;  // for `darkslam view --gt` (empty: none as a file)
};

struct ReportContext {
  std::string suite;
  std::string command_line;
  std::string machine;  // "host (N cores)"
  std::string date;     // ISO 8601, local time
  std::vector<SequenceInfo> sequences;  // table order
  std::vector<std::string> enhancers;   // column order
  size_t runs_per_cell = 0;
  size_t planned_runs = 0;
  size_t planned_matches = 0;
  bool interrupted = false;
  std::string resume_hint = "run the same command again to finish the rest";  // after "interrupted: "
  std::string matching_setup;  // "extractor ..., step K, first N frames"
  std::vector<std::string> precomputed;  // "zerodce (205 ms per frame)": enhanced once per sequence
  std::vector<std::string> cr_plots;                               // relative paths
  std::vector<std::pair<size_t, std::string>> trajectory_plots;    // cell index, relative path
};

std::string format_report(const ReportContext& context, const std::vector<RunRecord>& runs,
                          const std::vector<MatchRecord>& matches, const std::vector<Cell>& cells);
nlohmann::ordered_json results_json(const ReportContext& context, const std::vector<RunRecord>& runs,
                                    const std::vector<MatchRecord>& matches, const std::vector<Cell>& cells);

}  // namespace darkslam::bench
