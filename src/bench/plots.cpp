#include "bench/plots.h"

#include <fmt/format.h>

#include <algorithm>

#include "common/error.h"
#include "eval/plot.h"

namespace darkslam::bench {

void plot_cr_per_level(const std::filesystem::path& png, const LevelPlotInput& in, const std::vector<Cell>& cells) {
  const size_t n_enh = in.enhancers.size();
  const double spread = n_enh > 1 ? 0.5 : 0.0;  // total horizontal offset range within one level
  std::string data, plot;
  for (size_t k = 0; k < n_enh; ++k) {
    const bool has_data = std::any_of(cells.begin(), cells.end(), [&](const Cell& c) {
      return c.enhancer == in.enhancers[k] && c.cr &&
             std::find(in.sequences.begin(), in.sequences.end(), c.sequence) != in.sequences.end();
    });
    if (!has_data) continue;  // gnuplot refuses a plot element without points
    const double dx = n_enh > 1 ? -spread / 2 + spread * static_cast<double>(k) / static_cast<double>(n_enh - 1) : 0.0;
    std::string block = fmt::format("$e{} << EOD\n", k);
    for (size_t i = 0; i < in.sequences.size(); ++i) {
      for (const auto& c : cells) {
        if (c.sequence == in.sequences[i] && c.enhancer == in.enhancers[k] && c.cr) {
          block += fmt::format("{:.4f} {:.6f} {:.6f} {:.6f}\n", static_cast<double>(i) + dx, c.cr->median, c.cr->min,
                               c.cr->max);
        }
      }
    }
    data += block + "EOD\n";
    plot += fmt::format("{}$e{} using 1:2:3:4 with yerrorlines lw 2 pt {} ps 1.2 title {}", plot.empty() ? "" : ", ", k,
                        5 + static_cast<int>(k % 9), eval::gnuplot_quoted(in.enhancers[k]));
  }
  if (plot.empty()) fail("plot {}: no CR to draw", png.string());
  std::string tics;
  for (size_t i = 0; i < in.levels.size(); ++i) {
    tics += fmt::format("{}{} {}", i ? ", " : "", eval::gnuplot_quoted(in.levels[i]), i);
  }
  std::string s = data;
  s += "set encoding utf8\nset grid ytics\nset key outside right top box\n";
  s += fmt::format("set title {}\n", eval::gnuplot_quoted(in.title));
  s += "set ylabel 'Correct Rate (median, min-max over runs)'\nset xlabel 'level'\n";
  s += fmt::format("set xrange [-0.6:{:.1f}]\nset yrange [-0.02:1.05]\nset xtics ({})\n",
                   static_cast<double>(in.levels.size()) - 0.4, tics);
  s += "plot " + plot + "\n";
  eval::run_gnuplot_png(png, s, 1100, 560);
}

}  // namespace darkslam::bench
