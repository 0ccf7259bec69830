#include "pipeline/runner.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "common/error.h"
#include "common/interrupt.h"
#include "common/lookahead.h"
#include "common/progress.h"
#include "common/timer.h"
#include "io/atomic_file.h"
#include "pipeline/stepper.h"

namespace darkslam::pipeline {
namespace {

// The run's settings and camera: --config, else the dataset's settings file, else its intrinsics.
std::pair<io::Settings, io::CameraParams> settings_and_camera(const RunOptions& o, const io::Dataset& dataset) {
  io::Settings settings;
  if (!o.config.empty()) {
    settings = io::Settings::load(o.config);
  } else if (dataset.settings_file()) {
    settings = io::Settings::load(*dataset.settings_file());
    spdlog::info("settings: {} (the dataset's own; --config overrides it)", dataset.settings_file()->string());
  }
  std::optional<io::CameraParams> cam = settings.camera();
  if (!cam) cam = dataset.camera();
  if (!cam) {
    fail("no camera intrinsics: give --config SETTINGS.yaml with Camera.fx/fy/cx/cy (ORB-SLAM2 keys); dataset {} "
         "carries none",
         o.dataset);
  }
  return {std::move(settings), *cam};
}

// The source chain: the dataset from the start frame, blackouts, real-time arrival.
std::unique_ptr<FrameSource> make_source(const RunOptions& o, std::unique_ptr<io::Dataset> dataset,
                                         const RunClock& clock, double period_s) {
  std::unique_ptr<FrameSource> source =
      std::make_unique<DatasetSource>(std::move(dataset), clock, o.start_frame, o.max_frames);
  if (!o.blackouts.empty()) source = std::make_unique<BlackoutSource>(std::move(source), o.blackouts);
  if (o.realtime) source = std::make_unique<RealtimeSource>(std::move(source), clock, period_s);
  return source;
}

}  // namespace

nlohmann::json run(const RunOptions& o) {
  install_interrupt_handler();  // Ctrl-C ends the run with every output written
  auto dataset = io::open_dataset(o.dataset, o.dataset_options);
  const bool live = dataset->kind() == io::DatasetKind::Live;
  const std::string dataset_root = dataset->root().string();
  auto [settings, camera] = settings_and_camera(o, *dataset);
  Frontend frontend(std::move(settings), camera, o.frontend);
  spdlog::info("dataset {} ({}, {} frames), enhancer {}", dataset_root, io::to_string(dataset->kind()),
               dataset->size(), frontend.enhancer().spec());
  io::ensure_directory(o.out);

  RunClock clock;
  const double rate_hz = frontend.slam_options().frame_rate_hz;
  auto source = make_source(o, std::move(dataset), clock, 1.0 / (rate_hz > 0 ? rate_hz : 30.0));
  Progress progress("run", source->frames_expected(), o.progress);
  // A live camera paces itself, as does --realtime; inline mapping has nothing to wait for.
  Stepper stepper(frontend, !o.realtime && !live && o.frontend.mapping_thread);

  // Reads and prepares the next frame (nullopt at the end); in the look-ahead this runs on the
  // worker thread while the previous frame is tracked: it touches only the source, the enhancer
  // and the extractors.
  auto prepare = [&](std::optional<bool> extract_for_init) -> std::optional<PreparedFrame> {
    auto f = source->next();
    if (!f) return std::nullopt;
    return frontend.prepare(std::move(*f), extract_for_init);
  };
  auto first = prepare(std::nullopt);
  if (!first) fail("dataset {} has no frames to run on", o.dataset);
  frontend.start(first->gray.size());
  slam::System& system = frontend.system();

  // The look-ahead: frame k+1 is read, enhanced and extracted (for the extractor that tracking
  // needs now) while frame k is tracked; Frontend::extract extracts it again when frame k changed
  // what it needs, so the results are those of running the stages one after the other.
  std::optional<Lookahead<std::optional<PreparedFrame>>> lookahead;
  if (o.frontend.lookahead) lookahead.emplace();
  std::optional<PreparedFrame> current = std::move(first);
  std::optional<std::string> failure;
  while (current) {
    if ((failure = system.worker_failure())) break;  // a mapping thread died: stop, write what there is
    PreparedFrame& f = *current;
    FrameStep step;
    try {
      step = stepper.track(f, clock, [&] {
        if (o.observer) o.observer->on_extracted(f);
        if (lookahead) lookahead->start([&prepare, ahead = stepper.extract_ahead()] { return prepare(ahead); });
      });
    } catch (const slam::WorkerFailed&) {  // the thread died after the check above
      failure = system.worker_failure();
      if (lookahead && lookahead->running()) lookahead->get();  // the next frame's job uses the source
      break;
    }
    if (o.observer) o.observer->on_frame(f, step, system);
    const Recorder& recorder = stepper.recorder();
    const auto m = system.current_map();
    progress.update(recorder.frames(), fmt::format("{} | tracked {} | map {}: {} kf, {} pts",
                                                   io::to_string(step.result.outcome.state), recorder.tracked(),
                                                   m.map_id, m.keyframes, m.points));
    current = lookahead ? lookahead->get() : prepare(stepper.extract_ahead());
  }
  RunInfo info;
  info.run_s = clock.elapsed_s();
  progress.finish();
  info.interrupted = interrupted();
  info.failure = failure.value_or("");
  if (info.interrupted) {
    spdlog::info("stopped by a signal (Ctrl-C) after {} frames: writing the outputs", stepper.recorder().frames());
  }
  source->close();  // a live source stops reading before the final bundle adjustment
  info.frames_dropped = source->frames_dropped();
  info.frames_blacked_out = source->frames_blacked_out();
  system.finish();
  if (!o.save_map.empty()) {
    Stopwatch save_clock;
    info.saved_bytes = system.save_map(o.save_map);
    info.save_ms = save_clock.elapsed_ms();
    if (system.current_map().keyframes == 0) {
      spdlog::warn("saved map {} is empty: the current map {} has no keyframes (tracking lost the previous map and "
                   "has not initialized a new one)",
                   o.save_map, system.current_map().map_id);
    }
  }
  info.dataset = dataset_root;
  info.seed = o.frontend.seed;
  info.realtime = o.realtime;
  info.live = live;
  info.lookahead = o.frontend.lookahead;
  info.blackouts = o.blackouts;
  info.start_frame = o.start_frame;
  info.load_map = o.frontend.load_map;
  info.localize_only = o.frontend.localize_only;
  info.save_map = o.save_map;
  nlohmann::json summary = stepper.recorder().write(o.out, frontend, info);
  if (failure) {
    fail("{} (after {} frames); the outputs in {} hold the frames up to there", *failure, stepper.recorder().frames(),
         o.out.string());
  }
  return summary;
}

}  // namespace darkslam::pipeline
