// darkslam bench: the paper's experiments as one command (src/bench/runner.h). Every
// (sequence x enhancer x run) is a child `darkslam run`, every (sequence x enhancer) a child
// `darkslam matches`, in a bounded pool; results.json, results.csv, matching.csv, report.md and
// plots go into --out. Interrupted (Ctrl-C), it keeps what finished and resumes next time.
#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>

#include "bench/cluster.h"
#include "bench/plan.h"
#include "bench/process_pool.h"
#include "bench/runner.h"
#include "bench/suite.h"
#include "command.h"
#include "common/error.h"
#include "io/atomic_file.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_stop_requests = 0;

void on_stop_signal(int) {
  g_stop_requests = g_stop_requests + 1;
  if (g_stop_requests == 1) {
    static const char msg[] = "\nbench: stopping (finished runs are kept; run the same command again to resume). "
                              "Press Ctrl-C again to quit at once.\n";
    [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, msg, sizeof msg - 1);
  } else {
    ::_exit(130);  // the children die with us (PR_SET_PDEATHSIG)
  }
}

// Installs the handler for SIGINT and SIGTERM while alive; the previous handlers come back after.
class StopSignals {
 public:
  StopSignals() {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // no SA_RESTART: sleeps end early
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

// This process's command line, for the report.
std::string own_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string out;
  size_t start = 0;
  bool first = true;
  while (start < raw.size()) {
    size_t end = raw.find('\0', start);
    if (end == std::string::npos) end = raw.size();
    std::string arg = first ? std::string("darkslam") : raw.substr(start, end - start);
    first = false;
    if (arg.empty() || arg.find_first_of(" \t'\"$`\\") != std::string::npos) {
      std::string q = "'";
      for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      arg = q + "'";
    }
    out += (out.empty() ? "" : " ") + arg;
    start = end + 1;
  }
  return out;
}

fs::path absolute_or_empty(const std::string& p) { return p.empty() ? fs::path() : fs::absolute(p).lexically_normal(); }

struct BenchArgs {
  std::string suite = "paper";
  std::string out;
  size_t runs = 0;
  size_t jobs = 2;
  std::vector<std::string> enhancers;
  std::vector<std::string> datasets;
  std::string config;
  std::string rot_from = "positions";
  size_t max_frames = 0;
  std::string dark_benchmark;
  std::string shared;
  std::string models;
  double timeout = 0.0;
  bool no_matching = false;
  std::vector<std::string> run_args;
  bool retry_failed = false;
  double precompute_ms = 20.0;
  bool no_plots = false;
  bool quiet = false;
  uint64_t draw_seed = 0;
};

// The general suite's draw seed: --draw-seed, else the one OUT/draw_seed.txt keeps from an
// earlier invocation (resume), else a random one, written there.
uint64_t draw_seed_of(const BenchArgs& a, const CLI::App& sub) {
  using namespace darkslam;
  const fs::path file = absolute_or_empty(a.out) / "draw_seed.txt";
  uint64_t seed = a.draw_seed;
  if (!sub.count("--draw-seed")) {
    if (fs::exists(file)) {
      const std::string text = io::read_file(file);
      try {
        seed = std::stoull(text);
      } catch (const std::exception&) {
        fail("{}: expected the draw seed (an integer), found '{}'", file.string(), text);
      }
    } else {
      seed = std::random_device{}();
    }
  }
  io::ensure_directory(file.parent_path());
  io::write_text_atomic(file, fmt::format("{}\n", seed));
  spdlog::info("bench: suite general: render seeds drawn from {}-{} with --draw-seed {} (kept in {})",
               bench::kGeneralRenderSeeds.first, bench::kGeneralRenderSeeds.second, seed, file.string());
  return seed;
}

std::string shared_folder(const BenchArgs& a) {
  if (!a.shared.empty()) return a.shared;
  const char* env = std::getenv("DARKSLAM_SHARED");
  return env && *env ? env : "../shared";
}

darkslam::bench::Suite suite_of(const BenchArgs& a, const CLI::App& sub) {
  using namespace darkslam;
  const uint64_t draw_seed = a.suite == "general" && !a.out.empty() ? draw_seed_of(a, sub) : 1;
  bench::Suite suite = bench::load_suite(a.suite, absolute_or_empty(shared_folder(a)), draw_seed);
  bench::SuiteOverrides overrides;
  overrides.datasets = a.datasets;
  overrides.enhancers = a.enhancers;
  overrides.config = absolute_or_empty(a.config);
  overrides.scoring.rot_from = eval::parse_rotation_source(a.rot_from);
  if (sub.count("--runs")) overrides.runs = a.runs;
  if (sub.count("--max-frames")) overrides.max_frames = a.max_frames;
  overrides.no_matching = a.no_matching;
  overrides.run_args = a.run_args;
  bench::apply_overrides(suite, overrides);
  return suite;
}

fs::path own_executable() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) darkslam::fail("cannot find the darkslam executable (/proc/self/exe): {}", ec.message());
  return exe;
}

darkslam::bench::BenchOptions options_of(const BenchArgs& a) {
  darkslam::bench::BenchOptions o;
  o.out_dir = absolute_or_empty(a.out);
  o.executable = own_executable();
  o.shared_dir = absolute_or_empty(shared_folder(a));
  o.dark_benchmark_dir = absolute_or_empty(a.dark_benchmark);
  o.models_dir = absolute_or_empty(a.models);
  o.jobs = a.jobs;
  o.timeout_s = a.timeout;
  o.retry_failed = a.retry_failed;
  o.precompute_ms = a.precompute_ms;
  o.plots = !a.no_plots;
  o.progress = !a.quiet;
  o.command_line = own_command_line();
  o.should_stop = [] { return g_stop_requests > 0; };
  return o;
}

int run_bench_command(const BenchArgs& a, const CLI::App& sub) {
  using namespace darkslam;
  if (a.out.empty()) {
    std::fprintf(stderr, "bench: --out is required (or a subcommand: plan, job, collect)\n");
    return 2;
  }
  const bench::Suite suite = suite_of(a, sub);
  g_stop_requests = 0;
  StopSignals signals;
  const bench::BenchOptions o = options_of(a);

  bench::BenchSummary s;
  try {
    s = bench::run_bench(suite, o);
  } catch (const bench::Interrupted& e) {
    std::fprintf(stderr, "bench: %s; nothing recorded\n", e.what());
    return 130;
  }
  fmt::print("bench: {} of {} runs recorded ({} ok, {} failed, {} crashed, {} timed out; {} from before), {} of {} "
             "matching experiments\n",
             s.skipped_runs + s.finished_runs, s.planned_runs, s.ok, s.failed, s.crashed, s.timeout, s.skipped_runs,
             s.skipped_matches + s.finished_matches, s.planned_matches);
  fmt::print("wrote {}/report.md, results.json, results.csv, matching.csv\n", o.out_dir.string());
  std::fflush(stdout);
  if (s.interrupted) {
    std::fprintf(stderr, "bench: interrupted; run the same command again to do the rest\n");
    return 130;
  }
  return 0;
}

// The options that choose a suite and how its jobs run (bench and bench plan).
void add_suite_options(CLI::App& sub, const std::shared_ptr<BenchArgs>& a) {
  sub.add_option("--suite", a->suite,
                 "paper (tum_fr1_rpy and its four dark-benchmark levels, the rendered room at three light levels, 8 "
                 "enhancers, 5 runs), general (the room at five light levels x three gazes, kitti_seq1 and "
                 "slider_depth at five levels, fr1_rpy at five; 4 enhancers, 5 runs), smoke (a few minutes), or a "
                 "YAML/JSON suite file (README: darkslam bench)")
      ->capture_default_str();
  sub.add_option("--out", a->out, "Output folder: results.json, results.csv, matching.csv, report.md, plots/, runs/")
;
  sub.add_option("--runs", a->runs, "Runs per (sequence, enhancer), overriding the suite's (seeds 1..N)")
      ->check(CLI::PositiveNumber);
  sub.add_option("-j,--jobs", a->jobs, "Child processes at once")->check(CLI::PositiveNumber)->capture_default_str();
  sub.add_option("--enhancer", a->enhancers,
                 "Enhancer spec (darkslam enhance --list), repeatable: one of the suite's selects it (then only the "
                 "selected ones run), any other (e.g. onnx:model.onnx) is added");
  sub.add_option("--dataset", a->datasets,
                 "Sequence, repeatable: a suite sequence's name selects it (then only the selected ones run), a "
                 "dataset spec adds it (scored with --rot-from, run with --config)");
  sub.add_option("--config", a->config, "Settings file for the datasets added with --dataset (when they carry no intrinsics)");
  sub.add_option("--rot-from", a->rot_from, "Alignment rotation for the datasets added with --dataset")
      ->check(CLI::IsMember({"positions", "orientations"}))
      ->capture_default_str();
  sub.add_option("--max-frames", a->max_frames, "Only the first N frames of every sequence (0: all), overriding the suite");
  sub.add_option("--dark-benchmark", a->dark_benchmark,
                 "An existing build of make-dark-benchmark (folder with fr1_rpy_LEVEL); default: built into OUT/data "
                 "(about 2 minutes)");
  sub.add_option("--shared", a->shared, "The shared data folder (tools, tum_fr1_rpy); default $DARKSLAM_SHARED, then ../shared");
  sub.add_option("--models", a->models, "Folder of the learned enhancers' weights (default: $DARKSLAM_MODELS, ../shared/models)");
  sub.add_option("--timeout", a->timeout,
                 "Time limit of one run in seconds (default: the suite's, else 300 + 30 x the sequence's duration)")
      ->check(CLI::PositiveNumber);
  sub.add_flag("--no-matching", a->no_matching, "Skip the feature-matching experiment (Table I)");
  sub.add_option("--run-arg", a->run_args,
                 "An argument added to every darkslam run, repeatable, after the suite's run_args (e.g. "
                 "--run-arg=--no-mapping-thread)");
  sub.add_flag("--retry-failed", a->retry_failed, "Run again the runs recorded as failed, crashed or timed out");
  sub.add_option("--precompute-ms", a->precompute_ms,
                 "Enhancers slower than this per frame (ms, timed on the first frame) enhance each sequence once, "
                 "before its runs, which then read the enhanced frames (Zero-DCE, ONNX models); negative: never")
      ->capture_default_str();
  sub.add_flag("--no-plots", a->no_plots, "No PNG plots");
  sub.add_option("--draw-seed", a->draw_seed,
                 "Suite general: seed of the draw of its render seeds (default: the one OUT/draw_seed.txt keeps, "
                 "else random; printed and kept there)");
  sub.add_flag("-q,--quiet", a->quiet, "No progress line");
}

int plan_command(const BenchArgs& a, const CLI::App& sub, const darkslam::bench::ClusterOptions& cluster) {
  using namespace darkslam;
  if (a.out.empty()) {
    std::fprintf(stderr, "bench plan: --out is required\n");
    return 2;
  }
  const bench::Suite suite = suite_of(a, sub);
  g_stop_requests = 0;
  StopSignals signals;
  const bench::BenchOptions o = options_of(a);
  bench::Plan plan;
  try {
    plan = bench::make_plan(suite, o);
  } catch (const bench::Interrupted& e) {
    std::fprintf(stderr, "bench plan: %s; no plan written\n", e.what());
    return 130;
  }
  bench::write_cluster_files(plan, o.executable, cluster);
  bench::save_plan_json(plan, o.executable);  // last: a folder with plan.json is complete
  const size_t split = plan.first_non_enhance_job();
  const std::string dir = o.out_dir.string();
  const std::string enhance_part =
      split ? fmt::format("{} enhance-once (jobs 0-{}), then ", split, split - 1) : std::string("no enhance-once job; ");
  fmt::print("bench plan: {} jobs in {}/plan.json: {}{} SLAM runs and matching experiments (jobs {}-{})\n",
             plan.jobs.size(), dir, enhance_part, plan.jobs.size() - split, split, plan.jobs.size() - 1);
  fmt::print("  GNU parallel: {}/run-parallel.sh [-j N] [--sshlogin ...]\n", dir);
  fmt::print("  Slurm:        {}/submit-slurm.sh [SBATCH OPTIONS]\n", dir);
  fmt::print("  one job:      darkslam bench job {} N;  results: darkslam bench collect {}\n", dir, dir);
  return 0;
}

int job_command(const std::string& dir, size_t index, bool quiet) {
  using namespace darkslam;
  const bench::Plan plan = bench::load_plan(absolute_or_empty(dir));
  g_stop_requests = 0;
  StopSignals signals;
  const bench::JobOutcome r =
      bench::run_plan_job(plan, index, own_executable(), [] { return g_stop_requests > 0; });
  if (!r.recorded) {
    std::fprintf(stderr, "bench job: %s\n", r.note.c_str());
    return 130;
  }
  if (!quiet) fmt::print("bench job {}: {}\n", index, r.note);
  return 0;
}

int collect_command(const std::string& dir, bool no_plots) {
  using namespace darkslam;
  const bench::Plan plan = bench::load_plan(absolute_or_empty(dir));
  const bench::Collected records = bench::collect_records(plan);
  size_t not_ok = 0;
  for (const auto& r : records.runs) not_ok += r.status != bench::RunStatus::Ok;
  for (const auto& m : records.matches) not_ok += m.status != bench::RunStatus::Ok;
  bench::write_results(plan, records, !records.missing.empty(), !no_plots);
  fmt::print("bench collect: {} runs and {} matching experiments recorded ({} not ok); wrote {}/report.md, "
             "results.json, results.csv, matching.csv\n",
             records.runs.size(), records.matches.size(), not_ok, plan.out_dir.string());
  if (records.missing.empty()) return 0;
  std::string list;
  for (size_t i = 0; i < records.missing.size(); ++i) {
    if (i == 10) {
      list += fmt::format(" ... ({} more)", records.missing.size() - 10);
      break;
    }
    const size_t j = records.missing[i];
    list += fmt::format("{}{} ({})", i ? ", " : "", j, plan.jobs[j].folder.string());
  }
  std::fprintf(stderr, "bench collect: %zu of %zu jobs have no record (not run, lost or interrupted): %s; run them with "
               "`darkslam bench job %s N` and collect again\n",
               records.missing.size(), plan.jobs.size(), list.c_str(), dir.c_str());
  return 1;
}

darkslam::app::RunFn setup(CLI::App& sub) {
  auto a = std::make_shared<BenchArgs>();
  add_suite_options(sub, a);
  sub.require_subcommand(0, 1);

  CLI::App* plan = sub.add_subcommand(
      "plan", "Write the suite as a list of jobs (plan.json) with a GNU parallel job file and a Slurm array script");
  auto pa = std::make_shared<BenchArgs>();
  add_suite_options(*plan, pa);
  auto cluster = std::make_shared<darkslam::bench::ClusterOptions>();
  plan->add_option("--cpus-per-task", cluster->cpus_per_task, "Slurm: CPUs per task")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  plan->add_option("--mem-per-task", cluster->mem_per_task, "Slurm: memory per task (sbatch --mem)")->capture_default_str();

  CLI::App* job = sub.add_subcommand("job", "Run job N of a plan (from its job file or a Slurm array task)");
  auto job_dir = std::make_shared<std::string>();
  auto job_index = std::make_shared<size_t>(0);
  auto job_quiet = std::make_shared<bool>(false);
  job->add_option("DIR", *job_dir, "The plan's folder (bench plan --out)")->required();
  job->add_option("N", *job_index, "The job's number (0-based, as in the job files)")->required();
  job->add_flag("-q,--quiet", *job_quiet, "No line when it is done");

  CLI::App* collect = sub.add_subcommand("collect", "Merge a plan's job records into results.json/csv and report.md");
  auto collect_dir = std::make_shared<std::string>();
  auto collect_no_plots = std::make_shared<bool>(false);
  collect->add_option("DIR", *collect_dir, "The plan's folder (bench plan --out)")->required();
  collect->add_flag("--no-plots", *collect_no_plots, "No PNG plots");

  return [=, &sub] {
    if (plan->parsed()) return plan_command(*pa, *plan, *cluster);
    if (job->parsed()) return job_command(*job_dir, *job_index, *job_quiet);
    if (collect->parsed()) return collect_command(*collect_dir, *collect_no_plots);
    return run_bench_command(*a, sub);
  };
}

darkslam::app::Registration reg{"bench",
                                "The paper's experiments: SLAM runs (CR, ATE, timing) and feature matches per "
                                "sequence and enhancer, with a report",
                                setup};

}  // namespace
