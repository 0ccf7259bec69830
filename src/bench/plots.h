// The benchmark's pictures, drawn by gnuplot through eval/plot.h: CR per level per enhancer
// (one PNG per group of sequences); the trajectories of median runs use eval::write_plot.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "bench/report.h"

namespace darkslam::bench {

struct LevelPlotInput {
  std::string title;
  std::vector<std::string> sequences;  // x axis, in order
  std::vector<std::string> levels;     // their tick labels
  std::vector<std::string> enhancers;  // one line each
};

// Median CR with min-max error bars per level, one line per enhancer (offset a little so the
// bars stay apart). Cells without runs are skipped. Throws Error when gnuplot fails.
void plot_cr_per_level(const std::filesystem::path& png, const LevelPlotInput& input, const std::vector<Cell>& cells);

}  // namespace darkslam::bench
