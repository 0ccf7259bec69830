#include "view/live_view.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "common/timer.h"
#include "io/state_log.h"
#include "map/map_view.h"
#include "view/background_thread.h"
#include "view/state_json.h"

namespace darkslam::view {

struct LiveView::Snapshot {
  std::vector<FrameRecord> new_frames;  // since the last snapshot
  std::shared_ptr<const map::Map> map;
  std::shared_ptr<const feature::FrameFeatures> features;  // immutable once extracted
  std::vector<uint32_t> inliers;
  cv::Mat raw, enhanced;
};

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CPU time of the calling thread.
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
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

// The poses of the current map's frames, as tracked (loop closures move keyframes, not these);
// a long run's every k-th (and the last), at most about kMaxPoses, to bound the stream.
nlohmann::json trajectory_json(const std::vector<LiveView::FrameRecord>& history, int map_id) {
  constexpr size_t kMaxPoses = 20000;
  std::vector<const LiveView::FrameRecord*> poses;
  for (const auto& r : history) {
    if (r.T_w_c && r.map_id == map_id) poses.push_back(&r);
  }
  const size_t step = poses.size() / kMaxPoses + 1;
  std::vector<size_t> frame;
  std::vector<Vec3> p_w;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (i % step != 0 && i + 1 != poses.size()) continue;
    frame.push_back(poses[i]->index);
    p_w.push_back(poses[i]->T_w_c->translation());
  }
  return {{"frame", frame}, {"xyz", xyz_json(p_w)}, {"decimated", step}};
}

nlohmann::json frame_json(const LiveView::FrameRecord& r, const LiveView::Snapshot& s) {
  std::vector<float> kp;
  if (s.features) {
    kp.reserve(s.features->keypoints.size() * 2);
    for (const auto& k : s.features->keypoints) {
      kp.push_back(std::round(k.pt.x * 10) / 10);
      kp.push_back(std::round(k.pt.y * 10) / 10);
    }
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
    const double n = static_cast<double>(cost_.frames), k = static_cast<double>(std::max<size_t>(cost_.copies, 1));
    spdlog::info("viewer: {:.4f} ms per frame on the tracking thread (CPU {:.4f} ms; {} frames; {} handed to the page, "
                 "{:.3f} ms each, CPU {:.3f} ms; slowest frame {:.3f} ms)",
                 cost_.ms / n, cost_.cpu_ms / n, cost_.frames, cost_.copies, cost_.copy_ms / k, cost_.copy_cpu_ms / k,
                 cost_.max_ms);
  }
}

void LiveView::on_extracted(const pipeline::PreparedFrame& f) {
  Stopwatch clock;
  const double cpu0 = thread_cpu_ms();
  if (state_->watched() && !busy_.load() && now_s() - last_copy_s_ >= 1.0 / kMaxRateHz) {
    // Copies: the enhancer writes the next frame into the same buffer, the source may too. Into
    // buffers of our own, kept (no page faults), which the encoder reads only while busy_.
    taking_ = std::make_unique<Snapshot>();
    f.raw.copyTo(raw_buffer_);
    f.gray.copyTo(enhanced_buffer_);
    taking_->raw = raw_buffer_;
    taking_->enhanced = enhanced_buffer_;
    taking_->features = f.extracted.features;  // tracking takes them from the frame
  }
  frame_ms_ = clock.elapsed_ms();
  frame_cpu_ms_ = thread_cpu_ms() - cpu0;
}

void LiveView::on_frame(const pipeline::PreparedFrame& f, const pipeline::FrameStep& step,
                        const slam::System& system) {
  Stopwatch clock;
  const double cpu0 = thread_cpu_ms();
  pending_.push_back(record(f, step));
  // Never waits: the encoder (SCHED_BATCH), preempted while it holds the lock for a moment,
  // could keep the tracker waiting for as long; then this frame is not shown, a later one is.
  std::unique_lock<std::mutex> lock;
  if (taking_) lock = std::unique_lock(mutex_, std::try_to_lock);
  const bool copied = lock.owns_lock();
  if (copied) {
    taking_->map = system.current_map_ptr();
    taking_->inliers = step.result.outcome.inlier_keypoints;
    taking_->new_frames = std::move(pending_);
    pending_.clear();
    last_copy_s_ = now_s();
    busy_ = true;
    job_ = std::move(taking_);
    lock.unlock();
    wake_.notify_one();
  }
  taking_.reset();
  const double ms = frame_ms_ + clock.elapsed_ms();
  const double cpu_ms = frame_cpu_ms_ + thread_cpu_ms() - cpu0;
  frame_ms_ = frame_cpu_ms_ = 0;
  ++cost_.frames;
  cost_.ms += ms;
  cost_.cpu_ms += cpu_ms;
  cost_.max_ms = std::max(cost_.max_ms, ms);
  if (copied) {
    ++cost_.copies;
    cost_.copy_ms += ms;
    cost_.copy_cpu_ms += cpu_ms;
  }
}

void LiveView::encode_loop() {
  // Not niced: it takes the map's lock (map::view_of), and preempted while it holds it, it
  // would keep tracking and mapping waiting (priority inversion).
  run_in_background(0);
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
    try {
      publish(*s, history);
    } catch (const std::exception& e) {  // the page misses this update; the run goes on
      spdlog::warn("viewer: frame {} not shown: {}", history.empty() ? 0 : history.back().index, e.what());
    }
    s.reset();      // done with the tracker's buffers ...
    busy_ = false;  // ... which it may fill again from now on
  }
}

void LiveView::publish(const Snapshot& s, const std::vector<FrameRecord>& history) {
  const map::MapView m = map::view_of(*s.map);  // under the map's lock, off the tracking thread
  nlohmann::json j = {{"mode", "live"},
                      {"frames", history.size()},
                      {"map_id", m.map_id},
                      {"points", points_json(m)},
                      {"keyframes", keyframes_json(m)},
                      {"edges", edges_json(m)},
                      {"trajectory", trajectory_json(history, m.map_id)},
                      {"loops", m.loops.size()},
                      {"series", series_json(history)}};
  if (!history.empty()) j["frame"] = frame_json(history.back(), s);
  state_->publish(j.dump(), jpeg(s.raw), jpeg(s.enhanced));
}

}  // namespace darkslam::view
