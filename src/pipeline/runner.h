// A whole run on a dataset or live source, as `darkslam run` does it: the frame source and its
// decorators (start frame and count, blackouts, real-time arrival) -> Frontend (enhancement,
// extraction, tracking) -> Recorder (the output files), with the optional look-ahead and the
// offline pacing to mapping (pipeline::MappingPacer).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/dataset.h"
#include "pipeline/frontend.h"
#include "pipeline/observer.h"

namespace darkslam::pipeline {

struct RunOptions {
  std::string dataset;  // io::open_dataset spec (tum:PATH, camera:N, gst:PIPELINE, ...)
  io::DatasetOptions dataset_options;
  // Settings YAML; empty: the dataset's own (camera.yaml of a TUM layout) or its intrinsics.
  std::string config;
  FrontendOptions frontend;
  std::filesystem::path out;  // output folder
  bool realtime = false;      // frames arrive at their timestamps; late ones are dropped
  size_t start_frame = 0;
  size_t max_frames = 0;  // 0: all
  std::vector<Blackout> blackouts;
  std::string save_map;  // after the run, the current map to this file
  bool progress = true;  // a progress line on stderr
  FrameObserver* observer = nullptr;  // called after every frame (the live viewer); not owned
};

// Runs to the end of the source (or Ctrl-C), writes the outputs into options.out and returns
// the summary (summary.json).
nlohmann::json run(const RunOptions& options);

}  // namespace darkslam::pipeline
