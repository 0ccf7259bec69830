// The stages every frame goes through, shared by `darkslam run` (pipeline::Runner) and the
// library (darkslam::System, include/darkslam/darkslam.h), so that both give the same results:
// low-light enhancement, then ORB extraction and tracking in slam::System. The system is made
// with the first frame: the extractor's settings follow the image size.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "enhance/enhancer.h"
#include "io/settings.h"
#include "map/map_io.h"
#include "pipeline/frame_source.h"
#include "slam/system.h"

namespace darkslam::pipeline {

struct FrontendOptions {
  std::string enhancer = "auto";  // enhancement spec (`darkslam enhance --list`)
  std::string models;             // learned enhancers' weights (empty: $DARKSLAM_MODELS, ../shared/models)
  std::string vocabulary;         // overrides the settings' DarkSLAM.vocabulary when set
  uint64_t seed = 0;              // RANSAC sampling
  bool mapping_thread = true;     // false: mapping and loop closing inline (deterministic)
  bool loop_closing = true;
  // Extraction runs on a look-ahead thread of its own: its pyramid levels then run one after the
  // other there rather than competing for the cores with tracking and mapping.
  bool lookahead = false;
  std::string load_map;  // start in this saved map (see slam::System::load_map)
  bool localize_only = false;
};

// A frame enhanced and (once the system exists) extracted, ready to be tracked.
struct PreparedFrame {
  size_t index = 0;
  int64_t t_ns = 0;
  double due_s = 0;
  double arrival_s = 0;
  double read_ms = 0;  // SourceFrame::read_ms
  cv::Mat raw;   // the source image as read (shares its pixels; for the viewer)
  cv::Mat gray;  // enhanced
  enhance::FrameLight light;
  double enhance_ms = 0;
  slam::ExtractedFrame extracted;  // empty until the system exists
};

class Frontend {
 public:
  // camera: the intrinsics (a zero width/height is taken from the first frame).
  Frontend(io::Settings settings, io::CameraParams camera, const FrontendOptions& options);
  ~Frontend();
  Frontend(const Frontend&) = delete;
  Frontend& operator=(const Frontend&) = delete;

  // Enhances the frame and, when extract_for_init is given (the system exists), extracts its
  // features with that extractor. Touches only the enhancer and the extractors: it may run on a
  // look-ahead thread while track() tracks the previous frame.
  PreparedFrame prepare(SourceFrame frame, std::optional<bool> extract_for_init);
  // Makes the system for frames of `size` (Error when the camera has another size) and loads
  // the map to start in.
  void start(cv::Size size);
  bool started() const { return system_ != nullptr; }
  // Extracts the frame for the extractor tracking needs now, unless it was extracted ahead for
  // that one (so that results do not depend on what was extracted ahead). No prepare() may run
  // meanwhile: a look-ahead starts after it.
  void extract(PreparedFrame& frame);
  // Tracks the frame (extract()ed; starts the system on the first frame).
  slam::FrameResult process(PreparedFrame& frame);
  // Both, one after the other.
  slam::FrameResult track(PreparedFrame& frame) {
    extract(frame);
    return process(frame);
  }

  slam::System& system() { return *system_; }
  const slam::System& system() const { return *system_; }
  enhance::Enhancer& enhancer() { return *enhancer_; }
  const enhance::Enhancer& enhancer() const { return *enhancer_; }
  const io::CameraParams& camera() const { return camera_; }
  const FrontendOptions& options() const { return options_; }
  const slam::SlamOptions& slam_options() const { return slam_options_; }
  // The map loaded at start (FrontendOptions::load_map) and how long it took.
  const std::optional<map::MapFileInfo>& loaded_map() const { return loaded_; }
  double load_ms() const { return load_ms_; }
  // Frames extracted ahead for the extractor they turned out not to need.
  size_t frames_extracted_again() const { return extracted_again_; }

 private:
  io::Settings settings_;
  io::CameraParams camera_;
  FrontendOptions options_;
  slam::SlamOptions slam_options_;
  std::unique_ptr<enhance::Enhancer> enhancer_;
  std::unique_ptr<slam::System> system_;
  std::optional<map::MapFileInfo> loaded_;
  double load_ms_ = 0;
  size_t extracted_again_ = 0;
};

}  // namespace darkslam::pipeline
