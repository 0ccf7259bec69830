#include "bench/runner.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <ctime>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench/data.h"
#include "bench/plots.h"
#include "bench/precompute.h"
#include "bench/report.h"
#include "bench/score.h"
#include "common/error.h"
#include "common/progress.h"
#include "enhance/enhancer.h"
#include "eval/plot.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::bench {

namespace {

struct RunPlan {
  size_t sequence = 0, enhancer = 0, run = 0;
  fs::path folder;  // relative to the output folder
  std::vector<std::string> command;
  double timeout_s = 0.0;
};

struct MatchPlan {
  size_t sequence = 0, enhancer = 0;
  fs::path folder;
  std::vector<std::string> command;
  double timeout_s = 0.0;
};

std::string now_text() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M %Z", &tm);
  return buf;
}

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

// The stored record, when it belongs to the same command (else the folder is stale).
template <typename Record, typename Parse>
std::optional<Record> load_record(const fs::path& file, const std::vector<std::string>& command, Parse parse) {
  if (!fs::exists(file)) return std::nullopt;
  try {
    Record r = parse(nlohmann::json::parse(io::read_file(file)));
    if (r.command != command) return std::nullopt;
    return r;
  } catch (const std::exception& e) {
    spdlog::warn("bench: ignoring {} ({}): the run is done again", file.string(), e.what());
    return std::nullopt;
  }
}


void fill_match_record(const fs::path& dir, const ChildResult& child, MatchRecord& m) {
  m.status = run_status_of(child);
  m.detail = describe(child);
  m.wall_s = child.wall_s;
  if (m.status != RunStatus::Ok) return;
  try {
    const auto j = nlohmann::json::parse(io::read_file(dir / "matches.json"));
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

}  // namespace

double automatic_timeout_s(double sequence_duration_s) { return 300.0 + 30.0 * sequence_duration_s; }

BenchSummary run_bench(const Suite& suite, const BenchOptions& o) {
  suite.validate();
  if (o.executable.empty() || !fs::exists(o.executable)) fail("bench: the darkslam executable {} is missing", o.executable.string());
  // Every enhancer is built once here so that a bad spec or missing weights stop the bench
  // before hours of runs, not in every child.
  enhance::EnhancerOptions enhancer_options;
  enhancer_options.models_dir = o.models_dir;
  std::vector<std::unique_ptr<enhance::Enhancer>> enhancers;  // also timed below
  for (const auto& spec : suite.enhancers) enhancers.push_back(enhance::make_enhancer(spec, enhancer_options));

  io::ensure_directory(o.out_dir);
  DataOptions data_options;
  data_options.data_dir = o.out_dir / "data";
  data_options.shared_dir = o.shared_dir;
  data_options.dark_benchmark_dir = o.dark_benchmark_dir;
  data_options.progress = o.progress;
  data_options.should_stop = o.should_stop;
  const std::vector<PreparedSequence> sequences = prepare_sequences(suite, data_options);
  if (o.should_stop && o.should_stop()) throw Interrupted("interrupted while preparing the data");

  // ---- slow enhancers: each sequence enhanced once ----
  std::vector<std::string> precomputed_note;
  std::vector<std::vector<std::optional<Precomputed>>> pre(sequences.size(),
                                                           std::vector<std::optional<Precomputed>>(suite.enhancers.size()));
  if (o.precompute_ms >= 0 && !sequences.empty()) {
    io::DatasetOptions first_options;
    first_options.color = io::ColorMode::AsIs;  // as darkslam run reads it
    auto first = io::open_dataset(sequences.front().dataset, first_options)->next();
    if (!first) fail("bench: sequence {} has no frames", sequences.front().sequence.name);
    const std::vector<double> ms = time_enhancers(enhancers, first->image);
    PrecomputeOptions po;
    po.out_dir = o.out_dir;
    po.executable = o.executable;
    po.models_dir = o.models_dir;
    po.jobs = o.jobs;
    po.threshold_ms = o.precompute_ms;
    po.progress = o.progress;
    po.should_stop = o.should_stop;
    pre = precompute_enhanced(sequences, suite.enhancers, ms, po);
    for (size_t e = 0; e < suite.enhancers.size(); ++e) {
      if (ms[e] > o.precompute_ms) precomputed_note.push_back(fmt::format("{} ({:.3g} ms per frame)", suite.enhancers[e], ms[e]));
    }
  }

  // ---- plan ----
  std::vector<std::string> slugs;
  for (const auto& e : suite.enhancers) slugs.push_back(enhancer_slug(e));
  std::vector<RunPlan> run_plans;
  for (size_t k = 1; k <= suite.runs; ++k) {
    for (size_t s = 0; s < sequences.size(); ++s) {
      const PreparedSequence& p = sequences[s];
      for (size_t e = 0; e < suite.enhancers.size(); ++e) {
        RunPlan plan;
        plan.sequence = s;
        plan.enhancer = e;
        plan.run = k;
        plan.folder = fs::path("runs") / p.sequence.name / slugs[e] / fmt::format("run_{}", k);
        const auto& enhanced = pre[s][e];
        plan.command = {"run", "--dataset", enhanced ? enhanced->dataset : p.dataset};
        if (!p.config.empty()) plan.command.insert(plan.command.end(), {"--config", p.config.string()});
        plan.command.insert(plan.command.end(),
                            {"--enhancer", enhanced ? std::string("none") : suite.enhancers[e], "--seed", std::to_string(k)});
        if (!o.models_dir.empty()) plan.command.insert(plan.command.end(), {"--models", o.models_dir.string()});
        if (p.max_frames) plan.command.insert(plan.command.end(), {"--max-frames", std::to_string(p.max_frames)});
        plan.command.push_back("-q");
        plan.command.insert(plan.command.end(), suite.run_args.begin(), suite.run_args.end());
        plan.timeout_s = o.timeout_s > 0 ? o.timeout_s
                         : suite.timeout_s > 0 ? suite.timeout_s
                                               : automatic_timeout_s(p.duration_s());
        run_plans.push_back(std::move(plan));
      }
    }
  }
  std::vector<MatchPlan> match_plans;
  if (suite.matching.enabled) {
    for (size_t s = 0; s < sequences.size(); ++s) {
      const PreparedSequence& p = sequences[s];
      const size_t max_frames = suite.matching.max_frames ? suite.matching.max_frames : p.max_frames;
      for (size_t e = 0; e < suite.enhancers.size(); ++e) {
        MatchPlan plan;
        plan.sequence = s;
        plan.enhancer = e;
        plan.folder = fs::path("matching") / p.sequence.name / slugs[e];
        const auto& enhanced = pre[s][e];
        plan.command = {"matches", "--dataset", enhanced ? enhanced->dataset : p.dataset, "--enhancer",
                        enhanced ? std::string("none") : suite.enhancers[e],
                        "--step", std::to_string(suite.matching.step), "--quiet"};
        if (max_frames) plan.command.insert(plan.command.end(), {"--max-frames", std::to_string(max_frames)});
        if (!o.models_dir.empty()) plan.command.insert(plan.command.end(), {"--models", o.models_dir.string()});
        plan.timeout_s = o.timeout_s > 0 ? o.timeout_s
                         : suite.timeout_s > 0 ? suite.timeout_s
                                               : automatic_timeout_s(p.duration_s());
        match_plans.push_back(std::move(plan));
      }
    }
  }

  // ---- resume ----
  BenchSummary summary;
  summary.planned_runs = run_plans.size();
  summary.planned_matches = match_plans.size();
  std::vector<std::optional<RunRecord>> run_records(run_plans.size());
  std::vector<std::optional<MatchRecord>> match_records(match_plans.size());
  auto keep = [&](RunStatus status) { return status == RunStatus::Ok || !o.retry_failed; };
  for (size_t i = 0; i < run_plans.size(); ++i) {
    auto r = load_record<RunRecord>(o.out_dir / run_plans[i].folder / "result.json", run_plans[i].command,
                                    [](const nlohmann::json& j) { return run_record_from_json(j); });
    if (r && keep(r->status)) run_records[i] = std::move(r);
  }
  for (size_t i = 0; i < match_plans.size(); ++i) {
    auto r = load_record<MatchRecord>(o.out_dir / match_plans[i].folder / "result.json", match_plans[i].command,
                                      [](const nlohmann::json& j) { return match_record_from_json(j); });
    if (r && keep(r->status)) match_records[i] = std::move(r);
  }

  // ---- jobs: the first round of runs, then the matching experiments, then the other rounds ----
  struct JobRef {
    bool is_match;
    size_t plan;
  };
  std::vector<JobRef> refs;
  auto add_matches = [&] {
    for (size_t m = 0; m < match_plans.size(); ++m)
      if (!match_records[m]) refs.push_back({true, m});
  };
  const size_t round = sequences.size() * suite.enhancers.size();
  for (size_t i = 0; i < run_plans.size(); ++i) {
    if (i == round) add_matches();
    if (!run_records[i]) refs.push_back({false, i});
  }
  if (run_plans.size() <= round) add_matches();
  for (const auto& r : run_records) summary.skipped_runs += r.has_value();
  for (const auto& r : match_records) summary.skipped_matches += r.has_value();

  std::vector<ChildJob> jobs;
  for (const auto& ref : refs) {
    ChildJob job;
    const fs::path folder = o.out_dir / (ref.is_match ? match_plans[ref.plan].folder : run_plans[ref.plan].folder);
    const auto& command = ref.is_match ? match_plans[ref.plan].command : run_plans[ref.plan].command;
    job.argv = {o.executable.string()};
    job.argv.insert(job.argv.end(), command.begin(), command.end());
    if (ref.is_match) {
      job.argv.insert(job.argv.end(), {"--json", (folder / "matches.json").string()});
      job.log_file = folder / "matches.log";
    } else {
      job.argv.insert(job.argv.end(), {"--out", folder.string()});
      job.log_file = folder / "run.log";
    }
    job.timeout_s = ref.is_match ? match_plans[ref.plan].timeout_s : run_plans[ref.plan].timeout_s;
    jobs.push_back(std::move(job));
  }

  spdlog::info("bench: suite {}: {} runs ({} done before) and {} matching experiments ({} done before); {} to do "
               "with {} job{}",
               suite.name, summary.planned_runs, summary.skipped_runs, summary.planned_matches,
               summary.skipped_matches, jobs.size(), o.jobs, o.jobs == 1 ? "" : "s");

  // ---- run ----
  Progress progress("bench", jobs.size(), o.progress && !jobs.empty());
  size_t done = 0, bad = 0;
  PoolOptions pool;
  pool.jobs = o.jobs;
  pool.should_stop = o.should_stop;
  // Stale outputs of an older attempt must never mix into a new one; a folder is cleared when
  // its job starts, so an interruption leaves the records of jobs not yet started alone.
  pool.before_start = [&](size_t index) { io::reset_directory(jobs[index].log_file.parent_path()); };
  const size_t started = run_pool(jobs, pool, [&](size_t index, const ChildResult& child) {
    if (child.status == ChildStatus::Interrupted) return;  // no record: it runs again next time
    const JobRef& ref = refs[index];
    std::string note;
    if (ref.is_match) {
      const MatchPlan& plan = match_plans[ref.plan];
      MatchRecord m;
      m.sequence = sequences[plan.sequence].sequence.name;
      m.enhancer = suite.enhancers[plan.enhancer];
      m.folder = plan.folder;
      m.command = plan.command;
      m.step = suite.matching.step;
      fill_match_record(o.out_dir / plan.folder, child, m);
      io::write_text_atomic(o.out_dir / plan.folder / "result.json", to_json(m).dump(2) + "\n");
      note = fmt::format("matches {} {}: {}", m.sequence, m.enhancer,
                         m.mean_inliers ? fmt::format("{:.1f} inliers", *m.mean_inliers) : to_string(m.status));
      bad += m.status != RunStatus::Ok;
      match_records[ref.plan] = std::move(m);
      ++summary.finished_matches;
    } else {
      const RunPlan& plan = run_plans[ref.plan];
      const PreparedSequence& seq = sequences[plan.sequence];
      RunRecord r;
      r.sequence = seq.sequence.name;
      r.group = seq.sequence.group;
      r.level = seq.sequence.level;
      r.enhancer = suite.enhancers[plan.enhancer];
      r.run = plan.run;
      r.seed = plan.run;
      r.folder = plan.folder;
      r.command = plan.command;
      score_run(o.out_dir / plan.folder, seq, child, r);
      if (const auto& enhanced = pre[plan.sequence][plan.enhancer]) {
        // The frames were enhanced beforehand: that pass's time is this run's enhance time.
        r.ms.enhance = enhanced->enhance_ms;
        if (r.ms.total) *r.ms.total += enhanced->enhance_ms;
        r.note += fmt::format("{}frames enhanced once beforehand ({:.1f} ms per frame)", r.note.empty() ? "" : "; ",
                              enhanced->enhance_ms);
      }
      io::write_text_atomic(o.out_dir / plan.folder / "result.json", to_json(r).dump(2) + "\n");
      note = fmt::format("{} {} #{}: {}", r.sequence, r.enhancer, r.run,
                         r.status == RunStatus::Ok ? (r.cr ? fmt::format("CR {:.2f}", *r.cr) : std::string("ok"))
                                                   : to_string(r.status));
      bad += r.status != RunStatus::Ok;
      if (r.status != RunStatus::Ok) spdlog::warn("bench: {} {} run {}: {} ({})", r.sequence, r.enhancer, r.run, to_string(r.status), r.detail);
      run_records[ref.plan] = std::move(r);
      ++summary.finished_runs;
    }
    ++done;
    progress.update(done, fmt::format("{} not ok | {}", bad, note));
  });
  progress.finish();
  summary.interrupted = started < jobs.size() || done < jobs.size();

  // ---- report ----
  std::vector<RunRecord> runs;
  for (auto& r : run_records)
    if (r) runs.push_back(*r);
  std::vector<MatchRecord> matches;
  for (auto& m : match_records)
    if (m) matches.push_back(*m);
  for (const auto& r : runs) {
    summary.ok += r.status == RunStatus::Ok;
    summary.failed += r.status == RunStatus::Failed;
    summary.crashed += r.status == RunStatus::Crashed;
    summary.timeout += r.status == RunStatus::Timeout;
  }

  ReportContext ctx;
  ctx.suite = suite.name;
  ctx.command_line = o.command_line;
  ctx.machine = machine_text();
  ctx.precomputed = precomputed_note;
  ctx.date = now_text();
  ctx.enhancers = suite.enhancers;
  ctx.runs_per_cell = suite.runs;
  ctx.planned_runs = summary.planned_runs;
  ctx.planned_matches = summary.planned_matches;
  ctx.interrupted = summary.interrupted;
  ctx.matching_setup = fmt::format("step {}{}", suite.matching.step,
                                   suite.matching.max_frames ? fmt::format(", first {} frames", suite.matching.max_frames) : "");
  if (!matches.empty() && !matches.front().extractor.empty()) ctx.matching_setup = "extractor " + matches.front().extractor + ", " + ctx.matching_setup;
  std::vector<std::string> names;
  for (const auto& p : sequences) {
    names.push_back(p.sequence.name);
    ctx.sequences.push_back({p.sequence.name, p.sequence.group, p.sequence.level, p.dataset,
                             describe_scoring(p.sequence.scoring), p.frame_times_ns.size(),
                             p.ground_truth_file.string()});
  }
  const std::vector<Cell> cells = aggregate(runs, names, suite.enhancers);

  if (o.plots && !eval::gnuplot_available()) spdlog::warn("bench: gnuplot not found on PATH: no plots");
  if (o.plots && eval::gnuplot_available()) {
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
        plot_cr_per_level(o.out_dir / rel, in, cells);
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
      const auto scored = evaluate_run(o.out_dir / r.folder, *seq);
      if (!scored) continue;
      const fs::path rel = fs::path("plots") / "trajectories" / r.sequence / (enhancer_slug(r.enhancer) + ".png");
      const std::string title = fmt::format("{} / {}, run {} of {} (median CR): ATE RMSE {:.3f} m, CR {:.2f}", r.sequence,
                                            r.enhancer, r.run, cells[c].runs, scored->result.ate_m.rmse,
                                            scored->result.cr.cr);
      try {
        eval::write_plot(o.out_dir / rel,
                         eval::plot_input(scored->est, *seq->ground_truth, scored->result, eval_options(*seq), title));
        ctx.trajectory_plots.emplace_back(c, rel.string());
      } catch (const Error& e) {
        spdlog::warn("bench: no trajectory plot for {} {}: {}", r.sequence, r.enhancer, e.what());
      }
    }
  }

  io::write_text_atomic(o.out_dir / "results.json", results_json(ctx, runs, matches, cells).dump(2) + "\n");
  io::write_text_atomic(o.out_dir / "results.csv", runs_csv(runs));
  io::write_text_atomic(o.out_dir / "matching.csv", matches_csv(matches));
  io::write_text_atomic(o.out_dir / "report.md", format_report(ctx, runs, matches, cells));
  return summary;
}

}  // namespace darkslam::bench
