#include "bench/runner.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "bench/plan.h"
#include "common/error.h"
#include "common/progress.h"
#include "io/atomic_file.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::bench {

namespace {

struct StageResult {
  size_t to_do = 0, done = 0;
  bool interrupted = false;
};

// Runs the jobs [first, last) of the plan that have no record to keep, `jobs` at a time, and
// records each as it ends.
StageResult run_stage(const Plan& plan, size_t first, size_t last, const BenchOptions& o, const char* label) {
  std::vector<size_t> todo;
  std::vector<JobCommand> commands;
  std::vector<ChildJob> children;
  for (size_t i = first; i < last; ++i) {
    JobCommand command = resolve_command(plan, i);
    if (job_recorded(plan, i, command, o.retry_failed)) continue;
    children.push_back(child_job(plan, i, command, o.executable));
    commands.push_back(std::move(command));
    todo.push_back(i);
  }
  StageResult result;
  result.to_do = todo.size();
  if (todo.empty()) return result;
  Progress progress(label, todo.size(), o.progress);
  size_t bad = 0;
  PoolOptions pool;
  pool.jobs = o.jobs;
  pool.should_stop = o.should_stop;
  // Stale outputs of an older attempt must never mix into a new one; a folder is cleared when
  // its job starts, so an interruption leaves the records of jobs not yet started alone.
  pool.before_start = [&](size_t k) { io::reset_directory(plan.out_dir / plan.jobs[todo[k]].folder); };
  const size_t started = run_pool(children, pool, [&](size_t k, const ChildResult& child) {
    if (child.status == ChildStatus::Interrupted) return;  // no record: it runs again next time
    bool ok = true;
    const std::string note = record_job(plan, todo[k], commands[k], child, ok);
    bad += !ok;
    ++result.done;
    progress.update(result.done, fmt::format("{} not ok | {}", bad, note));
  });
  progress.finish();
  result.interrupted = started < todo.size() || result.done < todo.size();
  return result;
}

}  // namespace

double automatic_timeout_s(double sequence_duration_s) { return 300.0 + 30.0 * sequence_duration_s; }

BenchSummary run_bench(const Suite& suite, const BenchOptions& o) {
  const Plan plan = make_plan(suite, o);
  const size_t split = plan.first_non_enhance_job();

  const StageResult enhanced = run_stage(plan, 0, split, o, "enhance once");
  if (enhanced.interrupted) throw Interrupted("interrupted while enhancing the slow enhancers' sequences");

  BenchSummary summary;
  for (size_t i = split; i < plan.jobs.size(); ++i) {
    const bool is_run = plan.jobs[i].kind == JobKind::Run;
    summary.planned_runs += is_run;
    summary.planned_matches += !is_run;
  }
  const Collected before = collect_records(plan);
  auto kept = [&](const auto& records) {
    size_t n = 0;
    for (const auto& r : records) n += r.status == RunStatus::Ok || !o.retry_failed;
    return n;
  };
  summary.skipped_runs = kept(before.runs);
  summary.skipped_matches = kept(before.matches);
  const size_t to_do = summary.planned_runs + summary.planned_matches - summary.skipped_runs - summary.skipped_matches;
  spdlog::info("bench: suite {}: {} runs ({} done before) and {} matching experiments ({} done before); {} to do "
               "with {} job{}",
               suite.name, summary.planned_runs, summary.skipped_runs, summary.planned_matches,
               summary.skipped_matches, to_do, o.jobs, o.jobs == 1 ? "" : "s");

  const StageResult ran = run_stage(plan, split, plan.jobs.size(), o, "bench");
  const Collected records = collect_records(plan);
  summary.finished_runs = records.runs.size() - summary.skipped_runs;
  summary.finished_matches = records.matches.size() - summary.skipped_matches;
  summary.interrupted = ran.interrupted;
  for (const auto& r : records.runs) {
    summary.ok += r.status == RunStatus::Ok;
    summary.failed += r.status == RunStatus::Failed;
    summary.crashed += r.status == RunStatus::Crashed;
    summary.timeout += r.status == RunStatus::Timeout;
  }
  write_results(plan, records, summary.interrupted, o.plots);
  return summary;
}

}  // namespace darkslam::bench
