// A picture of one evaluation, drawn by gnuplot (Debian package gnuplot-nox): the top view of
// the aligned estimate against ground truth (the plane of largest spread), and the errors over
// time.
#pragma once

#include <filesystem>
#include <string>

#include "eval/evaluate.h"
#include "io/trajectory.h"

namespace darkslam::eval {

struct PlotInput {
  io::Trajectory gt;             // ground truth (cropped to the frames' span)
  io::Trajectory est_aligned;    // the whole estimate, aligned into the ground-truth world
  PoseErrors errors;             // per matched pair
  double ate_threshold_m = 0.10; // drawn as a line
  double gap_s = 1.0;            // lines break where consecutive poses are farther apart
  std::string title;
};

// Both trajectories of the evaluation, the estimate aligned with result.alignment.
PlotInput plot_input(const io::Trajectory& est, const io::Trajectory& gt, const EvalResult& result,
                     const EvalOptions& options, const std::string& title);

// Writes a PNG (temporary name, then rename). The top view shows the two axes along which the
// ground truth spreads most. Throws darkslam::Error when gnuplot is missing or fails.
void write_plot(const std::filesystem::path& png, const PlotInput& input);

// True when a gnuplot executable is on PATH.
bool gnuplot_available();

// Runs a gnuplot script that draws one PNG of width x height pixels (temporary name, then
// rename). `body` is the script after the terminal and output settings; data inline as
// datablocks or in files the caller keeps. Tries pngcairo, then the gd png terminal. Throws
// darkslam::Error when gnuplot is missing or fails.
void run_gnuplot_png(const std::filesystem::path& png, const std::string& body, int width_px, int height_px);
// `text` as a gnuplot single-quoted string literal.
std::string gnuplot_quoted(const std::string& text);

}  // namespace darkslam::eval
