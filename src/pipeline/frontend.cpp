#include "pipeline/frontend.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/timer.h"
#include "enhance/light.h"

namespace darkslam::pipeline {
namespace {

// The light of a frame whose enhancer did not measure it (every method but auto).
enhance::FrameLight measure_light(const cv::Mat& image) {
  cv::Mat gray = image;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  const enhance::LightEstimate e = enhance::estimate_light(gray, 4);
  enhance::FrameLight light;
  light.exposure_dn = e.mean_dn;
  light.noise_dn = e.noise_dn;
  return light;
}

}  // namespace

Frontend::Frontend(io::Settings settings, io::CameraParams camera, const FrontendOptions& options)
    : settings_(std::move(settings)), camera_(camera), options_(options) {
  slam_options_ = slam::SlamOptions::from(settings_);
  for (const std::string& key : slam::SlamOptions::unknown_keys(settings_)) {
    spdlog::warn("{}: not a settings key of darkslam, ignored (darkslam options lists them)", key);
  }
  if (!settings_.has("Camera.fps") && camera_.fps > 0) slam_options_.frame_rate_hz = camera_.fps;
  slam_options_.seed = options_.seed;
  if (!options_.vocabulary.empty()) slam_options_.vocabulary = options_.vocabulary;
  if (!options_.mapping_thread) slam_options_.local_mapping_thread = false;
  if (!options_.loop_closing) slam_options_.loop_closing = false;
  enhance::EnhancerOptions eopt;
  eopt.models_dir = options_.models;
  enhancer_ = enhance::make_enhancer(options_.enhancer, eopt);
}

Frontend::~Frontend() = default;

PreparedFrame Frontend::prepare(SourceFrame source, std::optional<bool> extract_for_init) {
  io::Frame& frame = source.frame;
  PreparedFrame p;
  p.index = frame.index;
  p.t_ns = frame.t_ns;
  p.due_s = source.due_s;
  p.arrival_s = source.arrival_s;
  p.read_ms = source.read_ms;
  Stopwatch clock;
  enhance::EnhanceOutput enhanced;
  enhancer_->apply_at(frame.image, frame.t_ns, enhanced);
  p.enhance_ms = clock.elapsed_ms();
  p.raw = frame.image;
  p.gray = enhanced.gray;
  p.light = std::isnan(enhanced.light.exposure_dn) ? measure_light(frame.image) : enhanced.light;
  if (extract_for_init) p.extracted = system_->extract(p.gray, p.index, *extract_for_init);
  return p;
}

void Frontend::start(cv::Size size) {
  if (camera_.width == 0 || camera_.height == 0) camera_.width = size.width, camera_.height = size.height;
  if (camera_.width != size.width || camera_.height != size.height) {
    fail("images are {}x{} but the camera is {}x{} (Camera.width/height)", size.width, size.height, camera_.width,
         camera_.height);
  }
  slam_options_.extractor.fit_to_image(size, settings_);
  if (options_.lookahead) slam_options_.extractor.parallel = false;
  spdlog::info("{}", io::describe(camera_));
  // One log line per group of keys, each with the log's time and level.
  std::istringstream echo(slam_options_.describe());
  for (std::string line; std::getline(echo, line);) spdlog::info("{}", line);
  system_ = std::make_unique<slam::System>(geometry::PinholeCamera(camera_), slam_options_);
  if (!options_.load_map.empty()) {
    Stopwatch clock;
    loaded_ = system_->load_map(options_.load_map, options_.localize_only);
    load_ms_ = clock.elapsed_ms();
    spdlog::info("loaded map {}: {} keyframes, {} points, {} bytes in {:.0f} ms{}", options_.load_map,
                 loaded_->keyframes, loaded_->points, loaded_->bytes, load_ms_,
                 options_.localize_only ? " (localization only)" : "");
  }
}

void Frontend::extract(PreparedFrame& f) {
  if (!system_) start(f.gray.size());
  const bool for_init = system_->initializing();
  if (!f.extracted.features || f.extracted.for_initialization != for_init) {
    extracted_again_ += f.extracted.features != nullptr;
    f.extracted = system_->extract(f.gray, f.index, for_init);
  }
}

slam::FrameResult Frontend::process(PreparedFrame& f) {
  if (!system_) start(f.gray.size());
  return system_->process(f.gray, f.t_ns, f.index, std::move(f.extracted));
}

}  // namespace darkslam::pipeline
