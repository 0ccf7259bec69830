// A benchmark as a list of independent jobs: what `darkslam bench` runs in its local pool and
// what `darkslam bench plan` writes for a cluster (bench/cluster.h).
//
// Jobs, in order: the enhance-once passes of slow enhancers (bench/precompute.h), then the SLAM
// runs of round 1, the matching experiments, and the other rounds. A run or matching experiment
// of a slow enhancer depends on its enhance-once job: it reads the enhanced frames when that job
// succeeded, and enhances every frame itself when it failed (its "direct" command), as the local
// pool always did.
//
// Every job writes only its own folder under the output folder: it clears the folder, runs its
// child there and writes result.json last (temp and rename). A folder with a result.json for the
// job's command is complete; one without is a job that never ran, ran elsewhere and was lost, or
// was interrupted, and it runs again from scratch.
//
// plan.json (written by save_plan) holds the suite, the prepared sequences and the jobs; it
// names paths under the output folder, which must be at the same path on every machine that
// runs a job (a shared filesystem).
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "bench/data.h"
#include "bench/precompute.h"
#include "bench/process_pool.h"
#include "bench/records.h"
#include "bench/runner.h"
#include "bench/suite.h"

namespace darkslam::bench {

enum class JobKind { Enhance, Run, Match };
std::string to_string(JobKind kind);  // "enhance", "run", "match"

struct Job {
  JobKind kind = JobKind::Run;
  size_t sequence = 0, enhancer = 0;
  size_t run = 0;                    // Run: 1-based (also its --seed)
  std::filesystem::path folder;      // relative to the output folder
  std::vector<std::string> command;  // darkslam's arguments, without the output ones
  std::optional<size_t> enhance_job;         // Run, Match: the enhance-once job they read from
  std::vector<std::string> direct_command;   // ... and their command when that job failed
  double timeout_s = 0.0;
};

struct Plan {
  Suite suite;
  std::vector<PreparedSequence> sequences;
  std::vector<Job> jobs;
  std::filesystem::path out_dir;     // absolute
  std::filesystem::path models_dir;  // empty: darkslam's default
  std::vector<std::string> precomputed;  // report note: "zerodce (205 ms per frame)"
  std::string command_line;              // of the command that planned
  std::string created;                   // date
  bool planned_by_command = true;        // false when read from plan.json (bench job, collect)

  size_t first_non_enhance_job() const;  // the enhance-once jobs come first
};

// Prepares the data (renders, the dark benchmark, simulated sequences: on this machine, into
// OUT/data), times the enhancers on the first frame and lists the jobs. Throws Error for bad
// enhancer specs and missing data.
Plan make_plan(const Suite& suite, const BenchOptions& options);

// What a job runs now: its command (for a run or matching experiment of a slow enhancer, the one
// that reads the enhanced frames when the enhance-once job succeeded, else the direct one).
struct JobCommand {
  std::vector<std::string> command;
  std::optional<Precomputed> precomputed;
};
JobCommand resolve_command(const Plan& plan, size_t job);

// The child process of a job (the darkslam executable with the command and its output options).
ChildJob child_job(const Plan& plan, size_t job, const JobCommand& command,
                   const std::filesystem::path& executable);

// True when the job's folder holds a record for this command that may be kept (any status, or
// only ok when retry_failed).
bool job_recorded(const Plan& plan, size_t job, const JobCommand& command, bool retry_failed);

// Scores what the child left in the job's folder and writes its result.json (atomically).
// Returns a one-line note for the progress line ("fr1_rpy auto #1: CR 0.97"); `ok` is false for a
// job whose record is not ok.
std::string record_job(const Plan& plan, size_t job, const JobCommand& command, const ChildResult& child, bool& ok);

// Every record the folders hold, in plan order; the jobs without a valid record for their
// current command are listed as missing.
struct Collected {
  std::vector<RunRecord> runs;
  std::vector<MatchRecord> matches;
  std::vector<size_t> missing;  // job indices
};
Collected collect_records(const Plan& plan);

// results.json, results.csv, matching.csv, report.md and the plots, from the records. The same
// for the local pool and for `darkslam bench collect`.
void write_results(const Plan& plan, const Collected& records, bool incomplete, bool plots);

// plan.json and the cluster files (bench/cluster.h) into plan.out_dir; load_plan reads plan.json
// back and reopens the sequences. Error for a folder without a plan, a malformed plan or one
// written by another version of darkslam.
void save_plan_json(const Plan& plan, const std::filesystem::path& executable);
Plan load_plan(const std::filesystem::path& dir);

// "2026-12-18 05:15 UTC": local time, for plan.json and the report.
std::string local_time_text();

// The version written into plans (and `darkslam --version`).
const char* darkslam_version();

}  // namespace darkslam::bench
