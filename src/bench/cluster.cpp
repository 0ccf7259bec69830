#include "bench/cluster.h"

#include <fmt/format.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/shell.h"
#include "io/atomic_file.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::bench {

namespace {

void write_script(const fs::path& file, const std::string& text) {
  io::write_text_atomic(file, text);
  fs::permissions(file, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                            fs::perms::others_exec);
}

std::string job_line(const fs::path& exe, const fs::path& dir, size_t index) {
  return fmt::format("{} bench job {} {}\n", shell_quoted(exe.string()), shell_quoted(dir.string()), index);
}

std::string parallel_script(const std::string& exe, const std::string& dir) {
  return fmt::format(R"SH(#!/usr/bin/env bash
# Runs this benchmark plan with GNU parallel: the enhance-once jobs, then the SLAM runs and
# matching experiments, then `darkslam bench collect`. Arguments go to parallel, e.g.
#   {dir}/run-parallel.sh -j 4
#   {dir}/run-parallel.sh --sshlogin 2/node1,2/node2   # this folder, the data and darkslam at
#                                                       # the same paths on every node
# Run it again to resume: the joblogs skip what finished, and a job whose folder already holds
# its record exits at once. A job exits non-zero only when it recorded nothing (interrupted, or
# it could not start); a SLAM run that failed is a recorded result.
set -uo pipefail
DIR={dir}
EXE={exe}
if [ -s "$DIR/jobs-enhance.txt" ]; then
  parallel --will-cite --joblog "$DIR/parallel-enhance.joblog" --resume-failed "$@" < "$DIR/jobs-enhance.txt"
fi
parallel --will-cite --joblog "$DIR/parallel-jobs.joblog" --resume-failed "$@" < "$DIR/jobs.txt"
exec "$EXE" bench collect "$DIR"
)SH",
                     fmt::arg("dir", dir), fmt::arg("exe", exe));
}

std::string slurm_script(const std::string& exe, const std::string& dir, size_t enhance_jobs, size_t jobs,
                         const ClusterOptions& o, int time_min) {
  return fmt::format(R"SH(#!/usr/bin/env bash
# Submits this benchmark plan to Slurm: an array of the enhance-once jobs (when there are any),
# an array of the SLAM runs and matching experiments after it (afterany), and the collect step
# after those (afterany). Arguments go to every sbatch (e.g. --partition=P --account=A); --wait
# (first argument) waits for the collect step and returns its exit status.
# Per task: {cpus} CPUs, {mem} memory, {time} minutes (the longest job's limit plus 5 minutes).
# Slurm's MaxArraySize limits an array's indices: longer lists are submitted in chunks.
# This folder, the data and darkslam must be at the same paths on every node.
set -euo pipefail
DIR={dir}
EXE={exe}
WAIT=()
if [ "${{1:-}}" = "--wait" ]; then WAIT=(--wait); shift; fi
MAX=$(scontrol show config 2>/dev/null | awk '$1 == "MaxArraySize" {{print $3}}')
MAX=${{MAX:-1001}}
mkdir -p "$DIR/slurm"

# submit FIRST LAST DEPENDENCY [SBATCH ARGS]: jobs FIRST..LAST as arrays; prints their ids a:b:c
submit() {{
  local first=$1 last=$2 dep=$3; shift 3
  local ids=() start=$first
  while [ "$start" -le "$last" ]; do
    local end=$(( start + MAX - 1 ))
    if [ "$end" -gt "$last" ]; then end=$last; fi
    local id
    id=$(sbatch --parsable ${{dep:+--dependency=afterany:$dep}} --array=0-$(( end - start )) \
      --job-name=darkslam-bench --cpus-per-task={cpus} --mem={mem} --time={time} \
      --output="$DIR/slurm/%A_%a.out" --export=ALL,DARKSLAM_JOB_OFFSET=$start "$@" "$DIR/slurm-task.sh")
    ids+=("${{id%%;*}}")
    start=$(( end + 1 ))
  done
  (IFS=:; echo "${{ids[*]}}")
}}

DEP=""
if [ {enhance} -gt 0 ]; then
  DEP=$(submit 0 {last_enhance} "" "$@")
  echo "enhance-once jobs: $DEP"
fi
RUNS=$(submit {enhance} {last} "$DEP" "$@")
echo "runs and matching experiments: $RUNS"
COLLECT=$(sbatch --parsable --dependency=afterany:$RUNS --job-name=darkslam-collect --time=60 \
  --output="$DIR/slurm/collect.out" ${{WAIT[@]+"${{WAIT[@]}}"}} "$@" \
  --wrap "$(printf '%q bench collect %q' "$EXE" "$DIR")")
echo "collect: ${{COLLECT%%;*}} (then $DIR/report.md; its log $DIR/slurm/collect.out)"
)SH",
                     fmt::arg("dir", dir), fmt::arg("exe", exe), fmt::arg("cpus", o.cpus_per_task),
                     fmt::arg("mem", o.mem_per_task), fmt::arg("time", time_min), fmt::arg("enhance", enhance_jobs),
                     fmt::arg("last_enhance", static_cast<long>(enhance_jobs) - 1),
                     fmt::arg("last", static_cast<long>(jobs) - 1));
}

}  // namespace

void write_cluster_files(const Plan& plan, const fs::path& executable, const ClusterOptions& o) {
  const fs::path& dir = plan.out_dir;
  const size_t split = plan.first_non_enhance_job();
  if (split == plan.jobs.size()) fail("bench plan: the plan has no SLAM runs or matching experiments");
  std::string enhance_list, job_list;
  for (size_t i = 0; i < plan.jobs.size(); ++i) (i < split ? enhance_list : job_list) += job_line(executable, dir, i);
  io::write_text_atomic(dir / "jobs-enhance.txt", enhance_list);
  io::write_text_atomic(dir / "jobs.txt", job_list);
  double longest_s = 0.0;
  for (const auto& job : plan.jobs) longest_s = std::max(longest_s, job.timeout_s);
  const int time_min = static_cast<int>(std::ceil(longest_s / 60.0)) + 5;
  const std::string exe = shell_quoted(executable.string()), qdir = shell_quoted(dir.string());
  write_script(dir / "run-parallel.sh", parallel_script(exe, qdir));
  write_script(dir / "submit-slurm.sh", slurm_script(exe, qdir, split, plan.jobs.size(), o, time_min));
  write_script(dir / "slurm-task.sh",
               fmt::format("#!/usr/bin/env bash\n# One Slurm array task of this plan (submit-slurm.sh).\n"
                           "exec {} bench job {} $(( DARKSLAM_JOB_OFFSET + SLURM_ARRAY_TASK_ID ))\n",
                           exe, qdir));
}

JobOutcome run_plan_job(const Plan& plan, size_t index, const fs::path& executable,
                        const std::function<bool()>& should_stop) {
  if (index >= plan.jobs.size()) {
    fail("bench job: job {} is out of range: {} has jobs 0 to {}", index, plan.out_dir.string(),
         plan.jobs.size() - 1);
  }
  const Job& job = plan.jobs[index];
  JobOutcome outcome;
  const JobCommand command = resolve_command(plan, index);
  if (job_recorded(plan, index, command, false)) {
    outcome.already_recorded = outcome.recorded = true;
    outcome.note = fmt::format("job {} ({}) is recorded already", index, job.folder.string());
    return outcome;
  }
  if (job.enhance_job && !command.precomputed) {
    outcome.note = fmt::format("its enhance-once job {} has no successful record: it enhances every frame itself; ",
                               *job.enhance_job);
  }
  io::reset_directory(plan.out_dir / job.folder);
  const ChildResult child = run_child(child_job(plan, index, command, executable), should_stop);
  if (child.status == ChildStatus::Interrupted) {
    outcome.note = fmt::format("job {} was interrupted: nothing recorded", index);
    return outcome;
  }
  outcome.recorded = true;
  outcome.note += record_job(plan, index, command, child, outcome.ok);
  return outcome;
}

}  // namespace darkslam::bench
