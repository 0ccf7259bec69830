#include "view/live_view.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "common/timer.h"
#include "io/state_log.h"
#include "view/state_json.h"

namespace darkslam::view {

struct LiveView::Snapshot {
  std::vector<FrameRecord> new_frames;  // since the last snapshot
  map::MapView map;
  std::vector<cv::Point2f> keypoints;
  std::vector<uint32_t> inliers;
  cv::Mat raw, enhanced;
  double copy_ms = 0;
};

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

float finite_or_zero(double v) { return std::isfinite(v) ? static_cast<float>(v) : 0.0f; }

LiveView::FrameRecord record(const pipeline::PreparedFrame& f, const pipeline::FrameStep& step) {
  LiveView::FrameRecord r;
  r.index = f.index;
  r.t_ns = f.t_ns;
  r.state = static_cast<int>(step.result.outcome.state);
  r.map_id = step.result.outcome.map_id;
  r.T_w_c = step.result.T_w_c;
  r.enhance_ms = static_cast<float>(step.times.enhance);
  r.extract_ms = static_cast<float>(step.times.extract);
  r.track_ms = static_cast<float>(step.times.track);
  r.exposure_dn = finite_or_zero(f.light.exposure_dn);
  r.noise_dn = finite_or_zero(f.light.noise_dn);
  r.gain = finite_or_zero(f.light.gain);
  r.keypoints = static_cast<int>(step.result.n_keypoints);
  r.inliers = step.result.outcome.inliers;
  return r;
}

LiveView::Snapshot copy_frame(const pipeline::PreparedFrame& f, const pipeline::FrameStep& step,
                              const slam::System& system) {
  LiveView::Snapshot s;
  s.map = system.current_map_view();
  if (f.extracted.features) {
    const auto& kps = f.extracted.features->keypoints;
    s.keypoints.reserve(kps.size());
    for (const auto& k : kps) s.keypoints.push_back(k.pt);
  }
  s.inliers = step.result.outcome.inlier_keypoints;
  // Copies: the images may be buffers the source or the enhancer reuse for the next frame.
  s.raw = f.raw.clone();
  s.enhanced = f.gray.clone();
  return s;
}

// The per-frame plots: the last kPlotFrames frames.
nlohmann::json series_json(const std::vector<LiveView::FrameRecord>& history) {
  const size_t from = history.size() > LiveView::kPlotFrames ? history.size() - LiveView::kPlotFrames : 0;
  std::vector<size_t> frame;
  std::vector<float> enhance, extract, track, exposure, noise, gain;
  std::vector<int> state;
  for (size_t i = from; i < history.size(); ++i) {
    const auto& r = history[i];
    frame.push_back(r.index);
    enhance.push_back(r.enhance_ms);
    extract.push_back(r.extract_ms);
    track.push_back(r.track_ms);
    exposure.push_back(r.exposure_dn);
    noise.push_back(r.noise_dn);
    gain.push_back(r.gain);
    state.push_back(r.state);
  }
  return {{"frame", frame},   {"enhance_ms", enhance}, {"extract_ms", extract}, {"track_ms", track},
          {"exposure_dn", exposure}, {"noise_dn", noise}, {"gain", gain}, {"state", state}};
}

// The poses of the current map's frames, as tracked (loop closures move keyframes, not these).
nlohmann::json trajectory_json(const std::vector<LiveView::FrameRecord>& history, int map_id) {
  std::vector<size_t> frame;
  std::vector<Vec3> p_w;
  for (const auto& r : history) {
    if (!r.T_w_c || r.map_id != map_id) continue;
    frame.push_back(r.index);
    p_w.push_back(r.T_w_c->translation());
  }
  return {{"frame", frame}, {"xyz", xyz_json(p_w)}};
}

nlohmann::json frame_json(const LiveView::FrameRecord& r, const LiveView::Snapshot& s) {
  std::vector<float> kp;
  kp.reserve(s.keypoints.size() * 2);
  for (const auto& p : s.keypoints) {
    kp.push_back(p.x);
    kp.push_back(p.y);
  }
  nlohmann::json j = {{"index", r.index},
                      {"t_s", static_cast<double>(r.t_ns) * 1e-9},
                      {"state", io::to_string(static_cast<io::TrackingState>(r.state))},
                      {"map_id", r.map_id},
                      {"width", s.enhanced.cols},
                      {"height", s.enhanced.rows},
                      {"keypoints", std::move(kp)},
                      {"inliers", s.inliers},
                      {"light", {{"exposure_dn", r.exposure_dn}, {"noise_dn", r.noise_dn}, {"gain", r.gain}}},
                      {"timing_ms", {{"enhance", r.enhance_ms}, {"extract", r.extract_ms}, {"track", r.track_ms}}}};
  if (r.T_w_c) j["pose"] = pose_json(*r.T_w_c);
  return j;
}

std::shared_ptr<const std::string> jpeg(const cv::Mat& image) {
  if (image.empty()) return nullptr;
  std::vector<uchar> bytes;
  cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, 80});
  return std::make_shared<const std::string>(bytes.begin(), bytes.end());
}

}  // namespace

LiveView::LiveView(std::shared_ptr<ViewState> state) : state_(std::move(state)) {
  nlohmann::json j = {{"mode", "live"}, {"frames", 0}};
  state_->publish(j.dump());
  thread_ = std::thread([this] { encode_loop(); });
}

LiveView::~LiveView() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  if (cost_.frames > 0) {
    spdlog::info("viewer: {:.4f} ms per frame on the tracking thread ({} frames, {} copies of {:.3f} ms)",
                 cost_.ms / static_cast<double>(cost_.frames), cost_.frames, cost_.copies,
                 cost_.copies ? cost_.copy_ms / static_cast<double>(cost_.copies) : 0.0);
  }
}

void LiveView::on_frame(const pipeline::PreparedFrame& f, const pipeline::FrameStep& step,
                        const slam::System& system) {
  Stopwatch clock;
  pending_.push_back(record(f, step));
  ++cost_.frames;
  const double t = now_s();
  if (state_->watched() && t - last_copy_s_ >= 1.0 / kMaxRateHz) {
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (lock.owns_lock() && !busy_) {
      lock.unlock();  // the encoder waits for busy_: copy outside the lock
      auto s = std::make_unique<Snapshot>(copy_frame(f, step, system));
      s->new_frames = std::move(pending_);
      pending_.clear();
      last_copy_s_ = t;
      lock.lock();
      job_ = std::move(s);
      busy_ = true;
      lock.unlock();
      wake_.notify_one();
      ++cost_.copies;
      cost_.copy_ms += clock.elapsed_ms();
    }
  }
  cost_.ms += clock.elapsed_ms();
}

void LiveView::encode_loop() {
  std::vector<FrameRecord> history;  // every frame so far, this thread's
  for (;;) {
    std::unique_ptr<Snapshot> s;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || job_; });
      if (!job_) return;  // stopping
      s = std::move(job_);
    }
    history.insert(history.end(), s->new_frames.begin(), s->new_frames.end());
    nlohmann::json j = {{"mode", "live"},
                        {"frames", history.size()},
                        {"map_id", s->map.map_id},
                        {"points", points_json(s->map)},
                        {"keyframes", keyframes_json(s->map)},
                        {"edges", edges_json(s->map)},
                        {"trajectory", trajectory_json(history, s->map.map_id)},
                        {"loops", s->map.loops.size()},
                        {"series", series_json(history)}};
    if (!history.empty()) j["frame"] = frame_json(history.back(), *s);
    try {
      state_->publish(j.dump(), jpeg(s->raw), jpeg(s->enhanced));
    } catch (const std::exception& e) {  // an image OpenCV cannot encode: the page goes on without it
      spdlog::warn("viewer: frame {}: {}", history.empty() ? 0 : history.back().index, e.what());
      state_->publish(j.dump());
    }
    std::lock_guard lock(mutex_);
    busy_ = false;
  }
}

}  // namespace darkslam::view
