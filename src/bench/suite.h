// What `darkslam bench` runs: sequences (with how each is scored), enhancers, runs per cell and
// the matching experiment. Built-in suites ("paper", "smoke") or a YAML/JSON suite file (schema
// in README, "darkslam bench").
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/alignment.h"

namespace darkslam::bench {

// How a sequence's runs are scored (eval/evaluate.h).
struct Scoring {
  eval::RotationSource rot_from = eval::RotationSource::Positions;
  double ate_threshold_m = 0.10;     // CR: t
  double aoe_threshold_deg = 10.0;   // CR: o
  double max_pose_interval_s = 1.0;  // CR: longest time one correct pose earns
  bool crop_to_frames = true;        // ground truth outside the frames' span is ignored
};

// A sequence rendered by sim/render_dataset.h (the room), cached under OUT/data/NAME.
struct RenderSpec {
  double lux = 1.0;     // [lx]
  int frames = 400;
  double fps = 20.0;    // [Hz]
  int laps = 2;
  uint64_t seed = 1;
  std::string gaze = "centre";  // centre, forward or outward (sim::Gaze)
};

// A dataset darkened by the simulator (sim/simulator.h, `darkslam simulate --preset`), cached
// under OUT/data/NAME.
struct SimulateSpec {
  std::string dataset;  // the well-lit source (a dataset spec)
  std::string preset;   // shaded, semidark, dark or extreme (the benchmark's exposure factors)
  uint64_t seed = 1;
};

// The options a rendered or simulated sequence is cached with (OUT/data/NAME/render.json,
// simulate.json), and back.
nlohmann::json render_key(const RenderSpec& render);
RenderSpec render_from_key(const nlohmann::json& key);
nlohmann::json simulate_key(const SimulateSpec& simulate);
SimulateSpec simulate_from_key(const nlohmann::json& key);

struct Sequence {
  std::string name;   // unique: names its folders and its row in the tables
  std::string group;  // sequences of one group share a CR-per-level plot (default: the name)
  std::string level;  // its label inside the group (default: the name)
  // Exactly one source:
  std::string dataset;                        // a dataset spec (io/dataset.h)
  std::string dark_benchmark_level;           // shaded, semidark, dark or extreme of make-dark-benchmark
  std::optional<RenderSpec> render;           // rendered room
  std::optional<SimulateSpec> simulate;       // a dataset darkened by the simulator
  std::filesystem::path config;               // settings file for `darkslam run`; empty: none
  Scoring scoring;
  size_t max_frames = 0;                      // 0: the suite's
};

struct MatchingSpec {
  bool enabled = true;
  size_t step = 1;
  size_t max_frames = 0;  // 0: the suite's max_frames (0: all)
};

struct Suite {
  std::string name;
  std::vector<Sequence> sequences;
  std::vector<std::string> enhancers;
  size_t runs = 5;
  size_t max_frames = 0;       // every sequence, unless it sets its own; 0: all frames
  MatchingSpec matching;
  double timeout_s = 0.0;      // per run; 0: automatic (300 s + 30 x the sequence's duration)
  std::vector<std::string> run_args;  // extra arguments for every `darkslam run`

  const Sequence* find(const std::string& name) const;
  // Error for no sequences, no enhancers, runs = 0, duplicate names, a sequence without
  // exactly one source.
  void validate() const;
};

// The enhancers of the paper's comparison: none, gamma:2, gamma:4, hist, clahe, zerodce,
// zerodcepp, sci:medium.
std::vector<std::string> paper_enhancers();

// The paper suite: tum_fr1_rpy (well-lit) and its four make-dark-benchmark levels, scored with
// the rotation from orientations (t 0.10 m, o 10 deg, 1 s), plus the rendered room at the
// shaded, semidark and dark presets (position alignment); 5 runs of every cell.
Suite paper_suite(const std::filesystem::path& shared_dir);
// A few minutes on a 2-core machine: a short rendered room at one level, 2 enhancers, 2 runs,
// a short matching experiment. Needs nothing outside the repository.
Suite smoke_suite();

// The generalization suite: the rendered room (800 frames, 2 laps) at the four presets and 0.3 lx
// with each gaze (centre, forward, outward), its render seeds drawn from kGeneralRenderSeeds by a
// generator seeded with draw_seed; kitti_seq1 and slider_depth as they are and darkened by the
// simulator at the four benchmark levels; fr1_rpy and its four levels. Enhancers auto, none,
// sci:medium and learned:darkslam_gan; 5 runs; no matching experiment. The real sequences are
// scored with the rotation from orientations (t 0.10 m, o 10 deg), the room with positions.
inline constexpr std::pair<uint64_t, uint64_t> kGeneralRenderSeeds{1000, 9999};
Suite general_suite(const std::filesystem::path& shared_dir, uint64_t draw_seed);

// Reads a suite file (YAML, or JSON, which YAML reads too). Relative paths are relative to the
// file's folder. Throws ParseError "FILE:LINE: ..." for malformed files, unknown keys, wrong
// types and bad values.
Suite load_suite_file(const std::filesystem::path& file);
// "paper", "smoke", "general" (its draw seed) or a suite file.
Suite load_suite(const std::string& name_or_file, const std::filesystem::path& shared_dir, uint64_t draw_seed = 1);

// Command-line additions (README: "--dataset and --enhancer"): a value naming one of the
// suite's sequences (enhancers) selects it, and once any is selected the unselected ones are
// dropped; any other value is added. Added datasets use `config` and `scoring`.
struct SuiteOverrides {
  std::vector<std::string> datasets;
  std::vector<std::string> enhancers;
  std::filesystem::path config;
  Scoring scoring;
  std::optional<size_t> runs;
  std::optional<size_t> max_frames;
  bool no_matching = false;
  std::vector<std::string> run_args;  // appended to the suite's run_args
};
void apply_overrides(Suite& suite, const SuiteOverrides& overrides);

// A folder name for an enhancer spec ("gamma:2" -> "gamma_2"): letters, digits, '.', '-', '=',
// '_' only; long specs (ONNX paths) are shortened and given a hash.
std::string enhancer_slug(const std::string& spec);

}  // namespace darkslam::bench
