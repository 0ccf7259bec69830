// One job of a plan: what it runs, how it is recorded, and the results made from all records
// (bench/plan.h). Shared by the local pool (runner.cpp) and `darkslam bench job` / `collect`.
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench/plan.h"
#include "bench/plots.h"
#include "bench/report.h"
#include "bench/score.h"
#include "common/error.h"
#include "eval/plot.h"
#include "io/atomic_file.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::bench {

namespace {

std::string machine_text() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::snprintf(host, sizeof host, "unknown host");
  return fmt::format("{} ({} cores)", host, std::thread::hardware_concurrency());
}

std::string describe_scoring(const Scoring& s) {
  return fmt::format("Sim(3), rotation from {}, t {:.2f} m, o {:g} deg, max pose interval {:g} s{}",
                     eval::to_string(s.rot_from), s.ate_threshold_m, s.aoe_threshold_deg, s.max_pose_interval_s,
                     s.crop_to_frames ? ", frame span cropped" : "");
}

nlohmann::json read_json(const fs::path& file) { return nlohmann::json::parse(io::read_file(file)); }

// The enhance-once job's result, when it succeeded for its command.
std::optional<Precomputed> precomputed_of(const Plan& plan, size_t enhance_job) {
  const Job& job = plan.jobs.at(enhance_job);
  const fs::path file = plan.out_dir / job.folder / "result.json";
  if (!fs::exists(file)) return std::nullopt;
  try {
    const auto j = read_json(file);
    if (j.at("command").get<std::vector<std::string>>() != job.command) return std::nullopt;
    if (j.value("status", "ok") != "ok") return std::nullopt;
    return Precomputed{(plan.out_dir / job.folder / "frames").string(), j.at("enhance_ms").get<double>()};
  } catch (const std::exception& e) {
    spdlog::warn("bench: ignoring {} ({})", file.string(), e.what());
    return std::nullopt;
  }
}

// The stored record of a run or matching experiment, when it belongs to `command`.
template <typename Record, typename Parse>
std::optional<Record> load_record(const fs::path& file, const std::vector<std::string>& command, Parse parse) {
  if (!fs::exists(file)) return std::nullopt;
  try {
    Record r = parse(read_json(file));
    if (r.command != command) return std::nullopt;
    return r;
  } catch (const std::exception& e) {
    spdlog::warn("bench: ignoring {} ({}): the job is done again", file.string(), e.what());
    return std::nullopt;
  }
}

std::optional<RunRecord> load_run(const fs::path& file, const std::vector<std::string>& command) {
  return load_record<RunRecord>(file, command, [](const nlohmann::json& j) { return run_record_from_json(j); });
}
std::optional<MatchRecord> load_match(const fs::path& file, const std::vector<std::string>& command) {
  return load_record<MatchRecord>(file, command, [](const nlohmann::json& j) { return match_record_from_json(j); });
}

void fill_match_record(const fs::path& dir, const ChildResult& child, MatchRecord& m) {
  m.status = run_status_of(child);
  m.detail = describe(child);
  m.wall_s = child.wall_s;
  if (m.status != RunStatus::Ok) return;
  try {
    const auto j = read_json(dir / "matches.json");
    const auto& row = j.is_array() ? j.at(0) : j;
    m.extractor = row.at("extractor").get<std::string>();
    m.step = row.at("step").get<size_t>();
    m.pairs = row.at("pairs").get<size_t>();
    m.mean_inliers = row.at("mean_inliers").get<double>();
    m.mean_matches = row.at("mean_matches").get<double>();
    m.mean_keypoints = row.at("mean_keypoints").get<double>();
  } catch (const std::exception& e) {
    m.status = RunStatus::Failed;
    m.detail += fmt::format("; matches.json unreadable: {}", e.what());
  }
}

std::string record_enhance(const Plan& plan, const Job& job, const ChildResult& child, bool& ok) {
  const fs::path dir = plan.out_dir / job.folder;
  const std::string what = fmt::format("enhance {} {}", plan.sequences[job.sequence].sequence.name,
                                       plan.suite.enhancers[job.enhancer]);
  nlohmann::ordered_json r;
  r["command"] = job.command;
  r["status"] = to_string(run_status_of(child));
  r["detail"] = describe(child);
  r["wall_s"] = child.wall_s;
  if (run_status_of(child) == RunStatus::Ok) {
    try {
      const auto j = read_json(dir / "enhance.json");
      r["frames"] = j.at("frames").get<size_t>();
      r["enhance_ms"] = j.at("enhance_ms").at("median").get<double>();
    } catch (const std::exception& e) {
      r["status"] = to_string(RunStatus::Failed);
      r["detail"] = fmt::format("enhance.json unreadable: {}", e.what());
    }
  }
  ok = r["status"] == "ok";
  if (!ok) {
    spdlog::warn("bench: {} failed ({}; see {}): its runs enhance every frame themselves", what,
                 r["detail"].get<std::string>(), (dir / "enhance.log").string());
  }
  io::write_text_atomic(dir / "result.json", r.dump(2) + "\n");
  return fmt::format("{}: {}", what, r["status"].get<std::string>());
}

}  // namespace

JobCommand resolve_command(const Plan& plan, size_t index) {
  const Job& job = plan.jobs.at(index);
  if (!job.enhance_job) return {job.command, std::nullopt};
  if (auto pre = precomputed_of(plan, *job.enhance_job)) return {job.command, pre};
  return {job.direct_command, std::nullopt};
}

ChildJob child_job(const Plan& plan, size_t index, const JobCommand& command, const fs::path& executable) {
  const Job& job = plan.jobs.at(index);
  const fs::path folder = plan.out_dir / job.folder;
  ChildJob child;
  child.argv = {executable.string()};
  child.argv.insert(child.argv.end(), command.command.begin(), command.command.end());
  switch (job.kind) {
    case JobKind::Enhance:
      child.argv.insert(child.argv.end(), {"--out", (folder / "frames").string(), "--json", (folder / "enhance.json").string()});
      child.log_file = folder / "enhance.log";
      break;
    case JobKind::Match:
      child.argv.insert(child.argv.end(), {"--json", (folder / "matches.json").string()});
      child.log_file = folder / "matches.log";
      break;
    case JobKind::Run:
      child.argv.insert(child.argv.end(), {"--out", folder.string()});
      child.log_file = folder / "run.log";
      break;
  }
  child.timeout_s = job.timeout_s;
  return child;
}

bool job_recorded(const Plan& plan, size_t index, const JobCommand& command, bool retry_failed) {
  const Job& job = plan.jobs.at(index);
  const fs::path file = plan.out_dir / job.folder / "result.json";
  auto keep = [&](RunStatus status) { return status == RunStatus::Ok || !retry_failed; };
  switch (job.kind) {
    case JobKind::Enhance: {
      if (!fs::exists(file)) return false;
      try {
        const auto j = read_json(file);
        return j.at("command").get<std::vector<std::string>>() == job.command &&
               keep(parse_run_status(j.value("status", "ok")));
      } catch (const std::exception&) {
        return false;
      }
    }
    case JobKind::Run: {
      const auto r = load_run(file, command.command);
      return r && keep(r->status);
    }
    case JobKind::Match: {
      const auto r = load_match(file, command.command);
      return r && keep(r->status);
    }
  }
  return false;
}

std::string record_job(const Plan& plan, size_t index, const JobCommand& command, const ChildResult& child, bool& ok) {
  const Job& job = plan.jobs.at(index);
  const fs::path dir = plan.out_dir / job.folder;
  const PreparedSequence& seq = plan.sequences.at(job.sequence);
  const std::string& enhancer = plan.suite.enhancers.at(job.enhancer);
  if (job.kind == JobKind::Enhance) return record_enhance(plan, job, child, ok);
  if (job.kind == JobKind::Match) {
    MatchRecord m;
    m.sequence = seq.sequence.name;
    m.enhancer = enhancer;
    m.folder = job.folder;
    m.command = command.command;
    m.step = plan.suite.matching.step;
    fill_match_record(dir, child, m);
    io::write_text_atomic(dir / "result.json", to_json(m).dump(2) + "\n");
    ok = m.status == RunStatus::Ok;
    return fmt::format("matches {} {}: {}", m.sequence, m.enhancer,
                       m.mean_inliers ? fmt::format("{:.1f} inliers", *m.mean_inliers) : to_string(m.status));
  }
  RunRecord r;
  r.sequence = seq.sequence.name;
  r.group = seq.sequence.group;
  r.level = seq.sequence.level;
  r.enhancer = enhancer;
  r.run = job.run;
  r.seed = job.run;
  r.folder = job.folder;
  r.command = command.command;
  score_run(dir, seq, child, r);
  if (const auto& enhanced = command.precomputed) {
    // The frames were enhanced beforehand: that pass's time is this run's enhance time.
    r.ms.enhance = enhanced->enhance_ms;
    if (r.ms.total) *r.ms.total += enhanced->enhance_ms;
    r.note += fmt::format("{}frames enhanced once beforehand ({:.1f} ms per frame)", r.note.empty() ? "" : "; ",
                          enhanced->enhance_ms);
  }
  io::write_text_atomic(dir / "result.json", to_json(r).dump(2) + "\n");
  ok = r.status == RunStatus::Ok;
  if (!ok) spdlog::warn("bench: {} {} run {}: {} ({})", r.sequence, r.enhancer, r.run, to_string(r.status), r.detail);
  return fmt::format("{} {} #{}: {}", r.sequence, r.enhancer, r.run,
                     r.status == RunStatus::Ok ? (r.cr ? fmt::format("CR {:.2f}", *r.cr) : std::string("ok"))
                                               : to_string(r.status));
}

Collected collect_records(const Plan& plan) {
  Collected c;
  for (size_t i = 0; i < plan.jobs.size(); ++i) {
    const Job& job = plan.jobs[i];
    const fs::path file = plan.out_dir / job.folder / "result.json";
    if (job.kind == JobKind::Enhance) {
      if (!job_recorded(plan, i, {job.command, std::nullopt}, false)) c.missing.push_back(i);
      continue;
    }
    const JobCommand command = resolve_command(plan, i);
    if (job.kind == JobKind::Run) {
      if (auto r = load_run(file, command.command)) {
        r->failure = failure_class(*r);  // records of an older version are classified as now
        c.runs.push_back(std::move(*r));
      } else {
        c.missing.push_back(i);
      }
    } else {
      if (auto m = load_match(file, command.command)) c.matches.push_back(std::move(*m));
      else c.missing.push_back(i);
    }
  }
  return c;
}

namespace {

void write_plots(const Plan& plan, const std::vector<RunRecord>& runs, const std::vector<Cell>& cells, ReportContext& ctx) {
  const auto& sequences = plan.sequences;
  const Suite& suite = plan.suite;
  std::vector<std::string> groups;
  for (const auto& p : sequences)
    if (std::find(groups.begin(), groups.end(), p.sequence.group) == groups.end()) groups.push_back(p.sequence.group);
  for (const auto& g : groups) {
    LevelPlotInput in;
    in.title = fmt::format("{}: Correct Rate per level ({} run{} per cell)", g, suite.runs, suite.runs == 1 ? "" : "s");
    for (const auto& p : sequences) {
      if (p.sequence.group != g) continue;
      in.sequences.push_back(p.sequence.name);
      in.levels.push_back(p.sequence.level);
    }
    in.enhancers = suite.enhancers;
    const fs::path rel = fs::path("plots") / fmt::format("cr_{}.png", enhancer_slug(g));
    try {
      plot_cr_per_level(plan.out_dir / rel, in, cells);
      ctx.cr_plots.push_back(rel.string());
    } catch (const Error& e) {
      spdlog::warn("bench: no CR plot for {}: {}", g, e.what());
    }
  }
  for (size_t c = 0; c < cells.size(); ++c) {
    if (!cells[c].median_run) continue;
    const RunRecord& r = runs[*cells[c].median_run];
    const auto seq = std::find_if(sequences.begin(), sequences.end(),
                                  [&](const PreparedSequence& p) { return p.sequence.name == r.sequence; });
    if (seq == sequences.end()) continue;
    const auto scored = evaluate_run(plan.out_dir / r.folder, *seq);
    if (!scored) continue;
    const fs::path rel = fs::path("plots") / "trajectories" / r.sequence / (enhancer_slug(r.enhancer) + ".png");
    const std::string title = fmt::format("{} / {}, run {} of {} (median CR): ATE RMSE {:.3f} m, CR {:.2f}", r.sequence,
                                          r.enhancer, r.run, cells[c].runs, scored->result.ate_m.rmse, scored->result.cr.cr);
    try {
      eval::write_plot(plan.out_dir / rel, eval::plot_input(scored->est, *seq->ground_truth, scored->result, eval_options(*seq), title));
      ctx.trajectory_plots.emplace_back(c, rel.string());
    } catch (const Error& e) {
      spdlog::warn("bench: no trajectory plot for {} {}: {}", r.sequence, r.enhancer, e.what());
    }
  }
}

}  // namespace

void write_results(const Plan& plan, const Collected& records, bool incomplete, bool plots) {
  const Suite& suite = plan.suite;
  ReportContext ctx;
  ctx.suite = suite.name;
  ctx.command_line = plan.command_line;
  ctx.machine = machine_text();
  ctx.precomputed = plan.precomputed;
  ctx.date = local_time_text();
  ctx.enhancers = suite.enhancers;
  ctx.runs_per_cell = suite.runs;
  for (const auto& job : plan.jobs) {
    ctx.planned_runs += job.kind == JobKind::Run;
    ctx.planned_matches += job.kind == JobKind::Match;
  }
  ctx.interrupted = incomplete;
  if (!plan.planned_by_command) {
    ctx.resume_hint = fmt::format("{} jobs have no record (`darkslam bench collect {}` lists them); run them, then collect again",
                                  records.missing.size(), plan.out_dir.string());
  }
  ctx.matching_setup = fmt::format("step {}{}", suite.matching.step,
                                   suite.matching.max_frames ? fmt::format(", first {} frames", suite.matching.max_frames) : "");
  const auto& matches = records.matches;
  if (!matches.empty() && !matches.front().extractor.empty()) ctx.matching_setup = "extractor " + matches.front().extractor + ", " + ctx.matching_setup;
  std::vector<std::string> names;
  for (const auto& p : plan.sequences) {
    names.push_back(p.sequence.name);
    ctx.sequences.push_back({p.sequence.name, p.sequence.group, p.sequence.level, p.dataset,
                             describe_scoring(p.sequence.scoring), p.frame_times_ns.size(), p.ground_truth_file.string()});
  }
  const std::vector<Cell> cells = aggregate(records.runs, names, suite.enhancers);
  if (plots && !eval::gnuplot_available()) spdlog::warn("bench: gnuplot not found on PATH: no plots");
  if (plots && eval::gnuplot_available()) write_plots(plan, records.runs, cells, ctx);

  const fs::path& out = plan.out_dir;
  io::write_text_atomic(out / "results.json", results_json(ctx, records.runs, matches, cells).dump(2) + "\n");
  io::write_text_atomic(out / "results.csv", runs_csv(records.runs));
  io::write_text_atomic(out / "matching.csv", matches_csv(matches));
  io::write_text_atomic(out / "report.md", format_report(ctx, records.runs, matches, cells));
}

}  // namespace darkslam::bench
