#include "eval/plot.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>

#include "common/error.h"
#include "common/shell.h"
#include "io/atomic_file.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::eval {

namespace {

// gnuplot single-quoted string: a quote is written twice.
std::string gp_string(const fs::path& p) {
  std::string out = "'";
  for (char c : p.string()) {
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

// Runs a command through the shell; its exit status, and its output (both streams) in `output`.
int run(const std::string& command, std::string& output) { return run_shell(command + " 2>&1", output); }

bool is_png(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::array<char, 8> sig{};
  in.read(sig.data(), sig.size());
  return in && std::string(sig.data(), sig.size()) == "\x89PNG\r\n\x1a\n";
}

}  // namespace

bool gnuplot_available() {
  std::string out;
  return run("command -v gnuplot", out) == 0;
}

PlotInput plot_input(const io::Trajectory& est, const io::Trajectory& gt, const EvalResult& result,
                     const EvalOptions& options, const std::string& title) {
  PlotInput in;
  in.gt = options.frames ? crop_to_span(gt, *options.frames) : gt;
  in.est_aligned.reserve(est.size());
  for (const auto& p : est) in.est_aligned.push_back({p.t_ns, result.alignment.apply(p.T_w_c)});
  in.errors = result.errors;
  in.ate_threshold_m = options.cr.ate_threshold_m;
  in.gap_s = options.cr.max_pose_interval_s;
  in.title = title;
  return in;
}

void write_plot(const fs::path& png, const PlotInput& input) {
  if (input.gt.empty() || input.est_aligned.empty()) fail("plot: nothing to draw (empty trajectory)");
  // The two axes along which the ground truth spreads most make the top view.
  Vec3 lo = input.gt.front().T_w_c.translation(), hi = lo;
  for (const auto& p : input.gt) {
    lo = lo.cwiseMin(p.T_w_c.translation());
    hi = hi.cwiseMax(p.T_w_c.translation());
  }
  const Vec3 extent = hi - lo;
  int drop = 0;
  extent.minCoeff(&drop);
  std::array<int, 2> axes{};
  for (int a = 0, k = 0; a < 3; ++a)
    if (a != drop) axes[static_cast<size_t>(k++)] = a;
  const char* names = "xyz";

  ScratchDir scratch("darkslam-plot");
  const int64_t t0 = input.gt.front().t_ns;
  // A blank line ends a line segment in gnuplot: tracks are broken where poses are missing.
  const int64_t gap_ns = static_cast<int64_t>(input.gap_s * 1e9);
  auto write_xy = [&](const fs::path& file, const io::Trajectory& traj) {
    std::ofstream out(file);
    for (size_t i = 0; i < traj.size(); ++i) {
      if (i > 0 && traj[i].t_ns - traj[i - 1].t_ns > gap_ns) out << "\n";
      const Vec3& x = traj[i].T_w_c.translation();
      out << fmt::format("{:.9g} {:.9g}\n", x(axes[0]), x(axes[1]));
    }
  };
  write_xy(scratch.path() / "gt.dat", input.gt);
  write_xy(scratch.path() / "est.dat", input.est_aligned);
  double max_error_m = input.ate_threshold_m;
  {
    std::ofstream out(scratch.path() / "err.dat");
    for (size_t i = 0; i < input.errors.size(); ++i) {
      if (i > 0 && input.errors.t_ns[i] - input.errors.t_ns[i - 1] > gap_ns) out << "\n";
      out << fmt::format("{:.6f} {:.9g} {:.9g}\n", io::ns_to_s(input.errors.t_ns[i] - t0), input.errors.trans_m[i],
                         input.errors.rot_deg[i]);
      max_error_m = std::max(max_error_m, input.errors.trans_m[i]);
    }
  }

  std::string s;
  s += "set encoding utf8\nset grid\nset key top left box opaque\n";
  s += fmt::format("set multiplot layout 1,2 title {}\n", gp_string(input.title));
  s += fmt::format("set title 'trajectory, {}-{} plane (largest spread)'\nset xlabel '{} (m)'\nset ylabel '{} (m)'\nset size ratio -1\n",
                   names[axes[0]], names[axes[1]], names[axes[0]], names[axes[1]]);
  s += fmt::format("plot {} using 1:2 with lines lw 2 lc rgb '#1a9850' title 'ground truth', "
                   "{} using 1:2 with lines lw 1.5 lc rgb '#d73027' title 'estimate (aligned)'\n",
                   gp_string(scratch.path() / "gt.dat"), gp_string(scratch.path() / "est.dat"));
  s += "set size noratio\nset title 'error over time'\nset xlabel 'time since the first ground truth (s)'\n";
  s += "set ylabel 'translation error (m)'\nset y2label 'orientation error (deg)'\nset ytics nomirror\nset y2tics\n";
  s += fmt::format("set yrange [0:{:.9g}]\nset y2range [0:*]\n", 1.15 * max_error_m);
  s += fmt::format("plot {} using 1:2 with lines lw 1.5 lc rgb '#d73027' title 'ATE (m)', "
                   "{} using 1:3 axes x1y2 with lines lw 1 lc rgb '#4575b4' title 'AOE (deg)', "
                   "{:.9g} with lines dt 2 lc rgb '#555555' title 'ATE threshold'\n",
                   gp_string(scratch.path() / "err.dat"), gp_string(scratch.path() / "err.dat"), input.ate_threshold_m);
  s += "unset multiplot\n";
  run_gnuplot_png(png, s, 1400, 620);
}

std::string gnuplot_quoted(const std::string& text) { return gp_string(text); }

void run_gnuplot_png(const fs::path& png, const std::string& body, int width_px, int height_px) {
  if (!gnuplot_available()) {
    fail("cannot write the plot {}: gnuplot not found on PATH (Debian: apt-get install gnuplot-nox)", png.string());
  }
  if (png.has_parent_path()) io::ensure_directory(png.parent_path());
  const fs::path temp = io::AtomicFile::temp_path_for(png);
  ScratchDir scratch("darkslam-plot");
  std::string output;
  int status = -1;
  // pngcairo draws anti-aliased; the plain gd png terminal is the fallback.
  for (const char* terminal : {"pngcairo", "png"}) {
    const fs::path script_file = scratch.path() / "plot.gp";
    {
      std::ofstream out(script_file);
      out << fmt::format("set terminal {} noenhanced size {},{}\n", terminal, width_px, height_px);
      out << fmt::format("set output {}\n", gp_string(temp));
      out << body << "\nset output\n";
    }
    output.clear();
    status = run("gnuplot " + shell_quoted(script_file.string()), output);
    if (status == 0 && is_png(temp)) break;
  }
  std::error_code ec;
  if (status != 0 || !is_png(temp)) {
    fs::remove(temp, ec);
    fail("gnuplot could not write the plot {} (exit status {}): {}", png.string(), status, output);
  }
  fs::rename(temp, png, ec);
  if (ec) {
    fs::remove(temp, ec);
    fail("cannot move the plot into place at {}: {}", png.string(), ec.message());
  }
}

}  // namespace darkslam::eval
