#include "bench/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "common/stats.h"

namespace darkslam::bench {

namespace {

using Json = nlohmann::ordered_json;

Json range_json(const std::optional<Range>& r) {
  if (!r) return nullptr;
  return {{"median", r->median}, {"min", r->min}, {"max", r->max}, {"n", r->n}};
}

template <typename T>
Json opt(const std::optional<T>& v) {
  return v ? Json(*v) : Json(nullptr);
}

std::optional<double> median_of(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  return median(v);
}

// "0.91 (0.10–0.97)"; one value alone when all runs agree or there is one.
std::string format_range(const std::optional<Range>& r, int decimals) {
  if (!r) return "–";
  const std::string m = fmt::format("{:.{}f}", r->median, decimals);
  const std::string lo = fmt::format("{:.{}f}", r->min, decimals), hi = fmt::format("{:.{}f}", r->max, decimals);
  if (r->n < 2 || lo == hi) return m;
  return fmt::format("{} ({}–{})", m, lo, hi);
}

std::string format_opt(const std::optional<double>& v, int decimals) {
  return v ? fmt::format("{:.{}f}", *v, decimals) : "–";
}

std::string md_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else out += c;
  }
  return out;
}

const std::string& label_of(const ReportContext& c, const std::string& sequence, std::string& storage) {
  for (const auto& s : c.sequences) {
    if (s.name == sequence) {
      storage = s.level != s.name ? fmt::format("{} ({})", s.name, s.level) : s.name;
      return storage;
    }
  }
  storage = sequence;
  return storage;
}

std::string table_header(const std::string& first, const std::vector<std::string>& columns) {
  std::string out = fmt::format("| {} |", first);
  for (const auto& c : columns) out += fmt::format(" {} |", md_escape(c));
  out += "\n|---|";
  for (size_t i = 0; i < columns.size(); ++i) out += "---:|";
  return out + "\n";
}


// Per run, the command that opens it in the web viewer (darkslam view), ground truth aligned
// as the scores were.
std::string views_section(const ReportContext& ctx, const std::vector<RunRecord>& runs) {
  if (runs.empty()) return {};
  std::string md = "## Viewing the runs\n\nEach run in the web viewer (map, keyframes, trajectory coloured by its error "
                   "against the ground truth; then open the address it prints, or add `--snapshot FILE.png`), from the "
                   "benchmark's output folder (runs that did not finish cleanly are left out):\n\n| sequence | enhancer | run | command |\n|---|---|---:|---|\n";
  for (const auto& r : runs) {
    if (r.status != RunStatus::Ok || r.folder.empty()) continue;  // no outputs to view
    const auto seq = std::find_if(ctx.sequences.begin(), ctx.sequences.end(),
                                  [&](const SequenceInfo& s) { return s.name == r.sequence; });
    const std::string gt = seq != ctx.sequences.end() && !seq->ground_truth_file.empty()
                               ? " --gt " + seq->ground_truth_file
                               : std::string();
    md += fmt::format("| {} | {} | {} | `darkslam view {}{}` |\n", md_escape(r.sequence), md_escape(r.enhancer), r.run,
                      r.folder.string(), gt);
  }
  return md + "\n";
}

}  // namespace

std::optional<Range> range_of(const std::vector<double>& values) {
  if (values.empty()) return std::nullopt;
  Range r;
  r.n = values.size();
  r.median = median(values);
  r.min = *std::min_element(values.begin(), values.end());
  r.max = *std::max_element(values.begin(), values.end());
  return r;
}

std::vector<Cell> aggregate(const std::vector<RunRecord>& records, const std::vector<std::string>& sequences,
                            const std::vector<std::string>& enhancers) {
  std::vector<Cell> cells;
  for (const auto& s : sequences) {
    for (const auto& e : enhancers) {
      Cell c;
      c.sequence = s;
      c.enhancer = e;
      std::vector<double> cr, cr_t, ate, c_ate, tracked, init, ms_e, ms_x, ms_t, ms_all;
      std::vector<size_t> with_ate;
      for (size_t i = 0; i < records.size(); ++i) {
        const RunRecord& r = records[i];
        if (r.sequence != s || r.enhancer != e) continue;
        ++c.runs;
        if (!r.failure.empty()) ++c.failures[r.failure];
        switch (r.status) {
          case RunStatus::Ok: ++c.ok; break;
          case RunStatus::Failed: ++c.failed; break;
          case RunStatus::Crashed: ++c.crashed; break;
          case RunStatus::Timeout: ++c.timeout; break;
        }
        if (r.status != RunStatus::Ok) {
          cr.push_back(0.0);  // a run that did not finish cleanly localized nothing we can score
          cr_t.push_back(0.0);
          continue;
        }
        if (r.cr) cr.push_back(*r.cr);
        if (r.cr_t) cr_t.push_back(*r.cr_t);
        if (r.ate_rmse_m) {
          ate.push_back(*r.ate_rmse_m);
          with_ate.push_back(i);
        }
        if (r.c_ate_rmse_m) c_ate.push_back(*r.c_ate_rmse_m);
        if (r.tracked_fraction) tracked.push_back(*r.tracked_fraction);
        if (r.init_time_s) init.push_back(*r.init_time_s);
        if (r.ms.enhance) ms_e.push_back(*r.ms.enhance);
        if (r.ms.extract) ms_x.push_back(*r.ms.extract);
        if (r.ms.track) ms_t.push_back(*r.ms.track);
        if (r.ms.total) ms_all.push_back(*r.ms.total);
      }
      c.cr = range_of(cr);
      c.cr_t = range_of(cr_t);
      c.ate_m = range_of(ate);
      c.c_ate_m = range_of(c_ate);
      c.tracked = range_of(tracked);
      c.init_s = range_of(init);
      c.ms_enhance = median_of(ms_e);
      c.ms_extract = median_of(ms_x);
      c.ms_track = median_of(ms_t);
      c.ms_total = median_of(ms_all);
      if (!with_ate.empty()) {
        std::sort(with_ate.begin(), with_ate.end(), [&](size_t a, size_t b) {
          const double cra = records[a].cr.value_or(0.0), crb = records[b].cr.value_or(0.0);
          if (cra != crb) return cra < crb;
          return *records[a].ate_rmse_m > *records[b].ate_rmse_m;  // ties: the lower ATE ranks higher
        });
        c.median_run = with_ate[with_ate.size() / 2];
      }
      cells.push_back(std::move(c));
    }
  }
  return cells;
}

std::string format_report(const ReportContext& ctx, const std::vector<RunRecord>& runs,
                          const std::vector<MatchRecord>& matches, const std::vector<Cell>& cells) {
  auto cell_at = [&](const std::string& s, const std::string& e) -> const Cell* {
    for (const auto& c : cells)
      if (c.sequence == s && c.enhancer == e) return &c;
    return nullptr;
  };
  size_t ok = 0, failed = 0, crashed = 0, timeout = 0;
  for (const auto& r : runs) {
    ok += r.status == RunStatus::Ok;
    failed += r.status == RunStatus::Failed;
    crashed += r.status == RunStatus::Crashed;
    timeout += r.status == RunStatus::Timeout;
  }
  std::string md;
  md += fmt::format("# DarkSLAM benchmark: suite `{}`\n\n", ctx.suite);
  md += fmt::format("- Command: `{}`\n", ctx.command_line);
  md += fmt::format("- Machine: {}; finished {}\n", ctx.machine, ctx.date);
  md += fmt::format("- SLAM runs: {} of {} done ({} ok, {} failed, {} crashed, {} timed out){}\n", runs.size(),
                    ctx.planned_runs, ok, failed, crashed, timeout,
                    ctx.interrupted ? "; **interrupted**: " + ctx.resume_hint : std::string());
  md += fmt::format("- Matching experiments: {} of {} done\n", matches.size(), ctx.planned_matches);
  if (!ctx.precomputed.empty()) {
    std::string list;
    for (const auto& p : ctx.precomputed) list += (list.empty() ? "" : ", ") + p;
    md += fmt::format("- Enhanced once per sequence (slow enhancers; the runs and matches read the enhanced frames, the "
                      "enhance time is that pass's median per frame): {}\n",
                      list);
  }
  md += "\n";
  md += "CR and CR-T count a run that failed, crashed or timed out as 0 (marked †n); ATE and C-ATE are taken over the "
        "runs that have them (at least 3 poses; C-ATE: at least one correct pose), [k/n] when not all do. Cells show "
        "the median over runs and (min–max).\n\n";

  std::vector<std::string> seq_names;
  for (const auto& s : ctx.sequences) seq_names.push_back(s.name);
  std::string label;

  // Table I
  md += "## Table I: feature matches\n\n";
  if (matches.empty()) {
    md += "Not run.\n\n";
  } else {
    md += fmt::format("Mean inliers of a fundamental-matrix RANSAC (1 px, 0.99) between frame pairs; {}.\n\n",
                      ctx.matching_setup);
    md += table_header("sequence", ctx.enhancers);
    for (const auto& s : seq_names) {
      md += fmt::format("| {} |", md_escape(label_of(ctx, s, label)));
      for (const auto& e : ctx.enhancers) {
        const auto it = std::find_if(matches.begin(), matches.end(),
                                     [&](const MatchRecord& m) { return m.sequence == s && m.enhancer == e; });
        if (it == matches.end()) md += " – |";
        else if (it->status != RunStatus::Ok || !it->mean_inliers) md += fmt::format(" {} |", to_string(it->status));
        else md += fmt::format(" {:.1f} |", *it->mean_inliers);
      }
      md += "\n";
    }
    md += "\n";
  }

  auto metric_table = [&](const std::string& title, const std::string& intro, auto&& cell_text) {
    md += fmt::format("## {}\n\n{}\n\n", title, intro);
    md += table_header("sequence", ctx.enhancers);
    for (const auto& s : seq_names) {
      md += fmt::format("| {} |", md_escape(label_of(ctx, s, label)));
      for (const auto& e : ctx.enhancers) {
        const Cell* c = cell_at(s, e);
        md += fmt::format(" {} |", c && c->runs ? cell_text(*c) : std::string("–"));
      }
      md += "\n";
    }
    md += "\n";
  };
  auto failures = [](const Cell& c) {
    const size_t bad = c.failed + c.crashed + c.timeout;
    return bad ? fmt::format(" †{}", bad) : std::string();
  };
  auto counted = [](const Cell& c, const std::optional<Range>& r) {
    const size_t n = r ? r->n : 0;
    return n < c.runs ? fmt::format(" [{}/{}]", n, c.runs) : std::string();
  };
  metric_table("Correct Rate (CR)", fmt::format("{} run{} per cell.", ctx.runs_per_cell, ctx.runs_per_cell == 1 ? "" : "s"),
               [&](const Cell& c) { return format_range(c.cr, 2) + failures(c); });
  metric_table("CR-T", "Correct time over the time from the first estimate.",
               [&](const Cell& c) { return format_range(c.cr_t, 2) + failures(c); });
  metric_table("ATE RMSE (m, whole run, Sim(3))", "Every pose of the run, aligned as the sequence's scoring says.",
               [&](const Cell& c) { return format_range(c.ate_m, 3) + counted(c, c.ate_m); });
  metric_table("C-ATE (m, correct poses)", "RMSE over the poses within the CR thresholds.",
               [&](const Cell& c) { return format_range(c.c_ate_m, 3) + counted(c, c.c_ate_m); });
  metric_table("Tracked fraction", "Frames with state OK over frames processed.",
               [&](const Cell& c) { return format_range(c.tracked, 2) + counted(c, c.tracked); });
  metric_table("Time to initialize (s)", "First OK frame minus the first frame; runs that never initialized are left out.",
               [&](const Cell& c) { return format_range(c.init_s, 2) + counted(c, c.init_s); });
  metric_table("Failures by class",
               fmt::format("Runs with CR below {:.2f}, each in the first class that fits: run failed, crashed or "
                           "timed out; never initialized (no OK frame in the first half); lost for good (none in the "
                           "last 10%); lost, new map (tracking went on in a second map); bad scale (alignment scale "
                           "not positive); tracked but inaccurate.",
                           kFailureCr),
               [&](const Cell& c) {
                 std::string text;
                 for (const auto& name : failure_classes()) {
                   const auto it = c.failures.find(name);
                   if (it != c.failures.end()) text += fmt::format("{}{} {}", text.empty() ? "" : ", ", it->second, name);
                 }
                 return c.runs == 0 ? std::string("–") : text.empty() ? std::string("none") : text;
               });

  // Time per frame, per enhancer over every sequence.
  md += "## Time per frame (ms)\n\nMedian over the runs (of every sequence) of each run's median per frame.\n\n";
  md += "| enhancer | enhance | extract | track | total | runs |\n|---|---:|---:|---:|---:|---:|\n";
  for (const auto& e : ctx.enhancers) {
    std::vector<double> en, ex, tr, to;
    for (const auto& r : runs) {
      if (r.enhancer != e || r.status != RunStatus::Ok) continue;
      if (r.ms.enhance) en.push_back(*r.ms.enhance);
      if (r.ms.extract) ex.push_back(*r.ms.extract);
      if (r.ms.track) tr.push_back(*r.ms.track);
      if (r.ms.total) to.push_back(*r.ms.total);
    }
    md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", md_escape(e), format_opt(median_of(en), 2),
                      format_opt(median_of(ex), 2), format_opt(median_of(tr), 2), format_opt(median_of(to), 2),
                      to.size());
  }
  md += "\n";

  if (!ctx.cr_plots.empty() || !ctx.trajectory_plots.empty()) {
    md += "## Plots\n\n";
    for (const auto& p : ctx.cr_plots) md += fmt::format("![CR per level]({})\n\n", p);
    if (!ctx.trajectory_plots.empty()) {
      md += "Trajectories of the median run (by CR) of each cell against ground truth, with the errors over time:\n\n";
      md += table_header("sequence", ctx.enhancers);
      for (const auto& s : seq_names) {
        md += fmt::format("| {} |", md_escape(label_of(ctx, s, label)));
        for (const auto& e : ctx.enhancers) {
          std::string link = "–";
          for (const auto& [index, path] : ctx.trajectory_plots) {
            if (index < cells.size() && cells[index].sequence == s && cells[index].enhancer == e) {
              const auto& c = cells[index];
              link = fmt::format("[run {}]({})", c.median_run ? runs[*c.median_run].run : 0, path);
            }
          }
          md += fmt::format(" {} |", link);
        }
        md += "\n";
      }
      md += "\n";
    }
  }

  const bool any_bad = std::any_of(runs.begin(), runs.end(), [](const RunRecord& r) { return r.status != RunStatus::Ok; }) ||
                       std::any_of(matches.begin(), matches.end(), [](const MatchRecord& m) { return m.status != RunStatus::Ok; });
  if (any_bad) {
    md += "## Runs that did not finish cleanly\n\n| sequence | enhancer | run | status | detail | folder |\n|---|---|---:|---|---|---|\n";
    for (const auto& r : runs) {
      if (r.status == RunStatus::Ok) continue;
      md += fmt::format("| {} | {} | {} | {} | {} | `{}` |\n", md_escape(r.sequence), md_escape(r.enhancer), r.run,
                        to_string(r.status), md_escape(r.detail + (r.note.empty() ? "" : "; " + r.note)),
                        r.folder.string());
    }
    for (const auto& m : matches) {
      if (m.status == RunStatus::Ok) continue;
      md += fmt::format("| {} | {} | matching | {} | {} | `{}` |\n", md_escape(m.sequence), md_escape(m.enhancer),
                        to_string(m.status), md_escape(m.detail), m.folder.string());
    }
    md += "\n";
  }

  md += views_section(ctx, runs);
  md += "## Sequences\n\n| sequence | group | level | frames | dataset | scoring |\n|---|---|---|---:|---|---|\n";
  for (const auto& s : ctx.sequences) {
    md += fmt::format("| {} | {} | {} | {} | `{}` | {} |\n", md_escape(s.name), md_escape(s.group), md_escape(s.level),
                      s.frames, s.dataset, md_escape(s.scoring));
  }
  return md;
}

nlohmann::ordered_json results_json(const ReportContext& ctx, const std::vector<RunRecord>& runs,
                                    const std::vector<MatchRecord>& matches, const std::vector<Cell>& cells) {
  Json j;
  j["suite"] = ctx.suite;
  j["command"] = ctx.command_line;
  j["machine"] = ctx.machine;
  j["precomputed_enhancers"] = ctx.precomputed;
  j["date"] = ctx.date;
  j["interrupted"] = ctx.interrupted;
  j["runs_per_cell"] = ctx.runs_per_cell;
  j["planned_runs"] = ctx.planned_runs;
  j["planned_matches"] = ctx.planned_matches;
  j["enhancers"] = ctx.enhancers;
  Json seqs = Json::array();
  for (const auto& s : ctx.sequences) {
    seqs.push_back({{"name", s.name}, {"group", s.group}, {"level", s.level}, {"dataset", s.dataset},
                    {"frames", s.frames}, {"scoring", s.scoring}});
  }
  j["sequences"] = seqs;
  Json r = Json::array();
  for (const auto& x : runs) r.push_back(to_json(x));
  j["runs"] = r;
  Json m = Json::array();
  for (const auto& x : matches) m.push_back(to_json(x));
  j["matching"] = m;
  Json c = Json::array();
  for (const auto& x : cells) {
    c.push_back({{"sequence", x.sequence},
                 {"enhancer", x.enhancer},
                 {"runs", x.runs},
                 {"ok", x.ok},
                 {"failed", x.failed},
                 {"crashed", x.crashed},
                 {"timeout", x.timeout},
                 {"cr", range_json(x.cr)},
                 {"cr_t", range_json(x.cr_t)},
                 {"ate_rmse_m", range_json(x.ate_m)},
                 {"c_ate_rmse_m", range_json(x.c_ate_m)},
                 {"tracked_fraction", range_json(x.tracked)},
                 {"init_time_s", range_json(x.init_s)},
                 {"failures", x.failures},
                 {"ms_per_frame",
                  {{"enhance", opt(x.ms_enhance)},
                   {"extract", opt(x.ms_extract)},
                   {"track", opt(x.ms_track)},
                   {"total", opt(x.ms_total)}}},
                 {"median_run", x.median_run ? Json(runs[*x.median_run].run) : Json(nullptr)}});
  }
  j["cells"] = c;
  return j;
}

}  // namespace darkslam::bench
