// A plan on schedulers (`darkslam bench plan | job | collect`): the files written beside
// plan.json, and one job run by itself.
//
//   jobs-enhance.txt   one command line per enhance-once job: `darkslam bench job DIR N`
//   jobs.txt           one per SLAM run and matching experiment (after the enhance-once jobs)
//   run-parallel.sh    GNU parallel: both lists in turn (joblogs, --resume-failed), then collect;
//                      its arguments go to parallel (-j 8, --sshlogin 4/node1,4/node2)
//   submit-slurm.sh    Slurm: a job array per list (the second afterany the first), then the
//                      collect step afterany them; its arguments go to every sbatch
//   slurm-task.sh      one array task: job DARKSLAM_JOB_OFFSET + SLURM_ARRAY_TASK_ID
//
// Shared filesystem: every machine that runs a job sees the output folder, the datasets and the
// darkslam executable at the paths of the machine that planned.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>

#include "bench/plan.h"

namespace darkslam::bench {

struct ClusterOptions {
  size_t cpus_per_task = 2;            // a SLAM run has a tracking and a mapping thread
  std::string mem_per_task = "4G";     // sbatch --mem
};

// Writes the files above into plan.out_dir (each atomically; the scripts executable).
void write_cluster_files(const Plan& plan, const std::filesystem::path& executable, const ClusterOptions& options);

struct JobOutcome {
  bool already_recorded = false;  // a record for its command was there: nothing run
  bool recorded = false;          // a record was written (of any status)
  bool ok = false;                // ... and it is ok
  std::string note;               // the progress note, or why nothing was recorded
};

// Runs job `index` of the plan: clears its folder, runs its child with its time limit and
// records it. Error for an index out of range; a job stopped by should_stop() is not recorded.
JobOutcome run_plan_job(const Plan& plan, size_t index, const std::filesystem::path& executable,
                        const std::function<bool()>& should_stop);

}  // namespace darkslam::bench
