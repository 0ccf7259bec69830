#include "bench/data.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <functional>
#include <nlohmann/json.hpp>

#include "bench/process_pool.h"
#include "common/error.h"
#include "eval/evaluate.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/text.h"
#include "sim/render_dataset.h"
#include "sim/sensor_model.h"
#include "sim/simulator.h"

namespace fs = std::filesystem;

namespace darkslam::bench {

double PreparedSequence::duration_s() const {
  if (frame_times_ns.size() < 2) return 0.0;
  return io::ns_to_s(frame_times_ns.back() - frame_times_ns.front());
}

namespace {

// OUT/data/NAME, made once by `make` into NAME.partial and renamed when complete; KEY_FILE
// holds the options it was made with, and a folder made with others is an error.
fs::path ensure_cached(const Sequence& s, const DataOptions& o, const std::string& key_file_name,
                       const nlohmann::json& key, const std::function<void(const fs::path&)>& make) {
  const fs::path dir = o.data_dir / s.name;
  const fs::path key_file = dir / key_file_name;
  if (fs::exists(dir)) {
    if (!fs::exists(key_file)) fail("{} exists but was not made by darkslam bench (no {}); remove it", dir.string(), key_file_name);
    const nlohmann::json cached = nlohmann::json::parse(io::read_file(key_file), nullptr, false);
    if (cached != key) {
      fail("{} was made with other options ({}; the suite asks for {}): remove it or use another --out", dir.string(),
           cached.dump(), key.dump());
    }
    return dir;
  }
  io::ensure_directory(o.data_dir);
  const fs::path partial = o.data_dir / (s.name + ".partial");
  fs::remove_all(partial);
  make(partial);
  io::write_text_atomic(partial / key_file_name, key.dump(2) + "\n");
  fs::rename(partial, dir);
  return dir;
}

fs::path ensure_rendered(const Sequence& s, const DataOptions& o) {
  return ensure_cached(s, o, "render.json", render_key(*s.render), [&](const fs::path& partial) {
    sim::RenderOptions r;
    r.lux = s.render->lux;
    r.frames = s.render->frames;
    r.fps = s.render->fps;
    r.laps = s.render->laps;
    r.seed = s.render->seed;
    r.gaze = s.render->gaze;
    r.progress = o.progress;
    r.validate();
    spdlog::info("bench: rendering {} ({} frames at {} lx, gaze {}) into {}", s.name, r.frames, r.lux, r.gaze,
                 (o.data_dir / s.name).string());
    sim::render_dataset(partial, r);
  });
}

fs::path ensure_simulated(const Sequence& s, const DataOptions& o) {
  return ensure_cached(s, o, "simulate.json", simulate_key(*s.simulate), [&](const fs::path& partial) {
    sim::SimulateOptions so;
    so.exposure = sim::sensor_preset(s.simulate->preset).exposure;
    so.seed = s.simulate->seed;
    so.progress = o.progress;
    so.validate();
    io::DatasetOptions dataset_options;
    dataset_options.color = io::ColorMode::Gray;
    auto source = io::open_dataset(s.simulate->dataset, dataset_options);
    spdlog::info("bench: darkening {} to {} (exposure {}) into {}", s.simulate->dataset, s.simulate->preset, so.exposure,
                 (o.data_dir / s.name).string());
    sim::simulate_dataset(*source, partial, so);
  });
}

bool level_complete(const fs::path& dir, const std::string& level) {
  return fs::exists(dir / ("fr1_rpy_" + level) / ".complete");
}

// The folder holding fr1_rpy_LEVEL: the given copy, or OUT/data/dark-benchmark built by the tool.
fs::path ensure_dark_benchmark(const std::string& level, const DataOptions& o) {
  if (!o.dark_benchmark_dir.empty()) {
    const fs::path d = o.dark_benchmark_dir / ("fr1_rpy_" + level);
    if (!fs::exists(d / "rgb.txt")) fail("--dark-benchmark {}: no level {} (missing {})", o.dark_benchmark_dir.string(), level, (d / "rgb.txt").string());
    if (!level_complete(o.dark_benchmark_dir, level)) {
      spdlog::warn("bench: {} has no .complete marker: make-dark-benchmark may not have finished it", d.string());
    }
    return o.dark_benchmark_dir;
  }
  const fs::path dir = o.data_dir / "dark-benchmark";
  if (level_complete(dir, level)) return dir;
  const fs::path tool = o.shared_dir / "tools" / "make-dark-benchmark";
  if (!fs::exists(tool)) {
    fail("the dark benchmark needs {} (give --shared DIR, or --dark-benchmark DIR with a built copy)", tool.string());
  }
  io::ensure_directory(dir);
  const fs::path log = o.data_dir / "make-dark-benchmark.log";
  spdlog::info("bench: building the dark benchmark into {} with {} (about 2 minutes; log {})", dir.string(),
               tool.string(), log.string());
  ChildJob job;
  job.argv = {"/bin/bash", tool.string(), dir.string()};  // a bash script (arrays, pipefail), not POSIX sh
  job.log_file = log;
  job.own_process_group = false;  // Ctrl-C reaches the tool's Python workers too
  const ChildResult r = run_child(job, o.should_stop);
  if (r.status == ChildStatus::Interrupted) throw Interrupted("interrupted while building the dark benchmark");
  if (r.status != ChildStatus::Exited || r.exit_code != 0 || !level_complete(dir, level)) {
    fail("make-dark-benchmark failed ({}); see {}", describe(r), log.string());
  }
  return dir;
}

}  // namespace

void open_prepared(PreparedSequence& p) {
  const Sequence& s = p.sequence;
  if (!p.config.empty() && !fs::exists(p.config)) fail("sequence {}: settings file {} not found", s.name, p.config.string());
  auto dataset = io::open_dataset(p.dataset);
  if (!dataset->camera() && p.config.empty()) {
    fail("sequence {}: dataset {} carries no intrinsics; give it a config (settings file)", s.name, p.dataset);
  }
  // TUM ground truth is read as `darkslam eval --gt` reads it (NaN poses skipped, repeated
  // mocap stamps allowed); other layouts give theirs converted to camera poses.
  const fs::path tum_gt = dataset->root() / "groundtruth.txt";
  if (dataset->kind() == io::DatasetKind::Tum && fs::exists(tum_gt)) {
    p.ground_truth = eval::read_trajectory_for_eval(tum_gt, io::TrajectoryFormat::Tum, true);
    p.ground_truth_file = fs::absolute(tum_gt);
  } else {
    p.ground_truth = dataset->ground_truth();
  }
  p.frame_times_ns = eval::dataset_frame_times(p.dataset);
  if (p.max_frames && p.frame_times_ns.size() > p.max_frames) p.frame_times_ns.resize(p.max_frames);
}

std::vector<PreparedSequence> prepare_sequences(const Suite& suite, const DataOptions& o) {
  // Given datasets are checked first: a typo must not wait for minutes of rendering.
  for (const auto& s : suite.sequences) {
    if (!s.dataset.empty()) io::open_dataset(s.dataset);
    if (s.simulate) io::open_dataset(s.simulate->dataset);
  }
  std::vector<PreparedSequence> out;
  for (const auto& s : suite.sequences) {
    if (o.should_stop && o.should_stop()) throw Interrupted("interrupted while preparing the data");
    PreparedSequence p;
    p.sequence = s;
    p.config = s.config;
    p.max_frames = s.max_frames ? s.max_frames : suite.max_frames;
    if (s.render) {
      p.dataset = ensure_rendered(s, o).string();
    } else if (s.simulate) {
      p.dataset = ensure_simulated(s, o).string();
    } else if (!s.dark_benchmark_level.empty()) {
      p.dataset = (ensure_dark_benchmark(s.dark_benchmark_level, o) / ("fr1_rpy_" + s.dark_benchmark_level)).string();
      if (p.config.empty()) p.config = o.shared_dir / "data" / "tum_fr1_rpy" / "camera.yaml";
    } else {
      p.dataset = s.dataset;
    }
    open_prepared(p);
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace darkslam::bench
