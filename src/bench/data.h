// The sequences of a suite made ready to run: the dark benchmark built with
// ../shared/tools/make-dark-benchmark (or an existing copy), rendered rooms rendered once into
// OUT/data (deterministic, reused while their options are unchanged), and every dataset opened
// to read its frame times and ground truth.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bench/suite.h"
#include "io/trajectory.h"

namespace darkslam::bench {

struct DataOptions {
  std::filesystem::path data_dir;            // cache for rendered and generated sequences (OUT/data)
  std::filesystem::path shared_dir;          // ../shared (the tool and tum_fr1_rpy)
  std::filesystem::path dark_benchmark_dir;  // an existing build of the levels; empty: build into data_dir
  bool progress = true;
  std::function<bool()> should_stop;         // polled while the benchmark tool runs
};

struct PreparedSequence {
  Sequence sequence;
  std::string dataset;              // resolved dataset spec
  std::filesystem::path config;     // settings for darkslam run; empty: none
  size_t max_frames = 0;            // effective limit; 0: all
  std::vector<int64_t> frame_times_ns;   // the frames a run processes (after max_frames)
  std::optional<io::Trajectory> ground_truth;
  // The ground-truth file as `darkslam eval --gt` and `darkslam view --gt` read it (absolute):
  // TUM layouts' groundtruth.txt; empty for layouts whose ground truth is converted on reading.
  std::filesystem::path ground_truth_file;
  double duration_s() const;        // last minus first frame time
};

// Builds what is missing and opens every sequence. Throws Error with a clear message for a
// missing dataset or shared folder, a failing benchmark tool, or a rendered sequence cached
// with other options.
std::vector<PreparedSequence> prepare_sequences(const Suite& suite, const DataOptions& options);

// Fills ground_truth, ground_truth_file and frame_times_ns of a sequence whose dataset, config
// and max_frames are set (its data prepared). Error for a missing settings file or dataset.
void open_prepared(PreparedSequence& sequence);

}  // namespace darkslam::bench
