// The live run's side of the viewer (`darkslam run --view`): a pipeline::FrameObserver. On the
// tracking thread it keeps each frame's pose, state, light and stage timings (a few hundred
// bytes) and, only while someone watches (ViewState::watched), at most kMaxRateHz and while its
// encoder is idle, copies the frame's two images (before the look-ahead may reuse their
// buffers) and takes shared pointers to the frame's features and to the current map. The
// encoder, a thread of its own, copies the map under the map's lock (map::view_of), builds the
// JSON and the JPEGs and publishes them.
#pragma once

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "pipeline/observer.h"
#include "view/view_state.h"

namespace darkslam::view {

class LiveView : public pipeline::FrameObserver {
 public:
  static constexpr double kMaxRateHz = 10.0;
  static constexpr size_t kPlotFrames = 600;  // frames in the timing and light plots

  explicit LiveView(std::shared_ptr<ViewState> state);
  ~LiveView() override;
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  void on_extracted(const pipeline::PreparedFrame& frame) override;
  void on_frame(const pipeline::PreparedFrame& frame, const pipeline::FrameStep& step,
                const slam::System& system) override;

  // Time the two calls took on the tracking thread, summed over frames, and over the frames
  // that handed a copy to the encoder; the slowest frame. Wall time (which includes the time
  // the thread was preempted by other processes) and the thread's CPU time.
  struct Cost {
    size_t frames = 0, copies = 0;
    double ms = 0, copy_ms = 0, max_ms = 0;
    double cpu_ms = 0, copy_cpu_ms = 0;
  };
  Cost cost() const { return cost_; }

  // One frame's line in the history.
  struct FrameRecord {
    size_t index = 0;
    int64_t t_ns = 0;
    int state = 0;  // io::TrackingState
    int map_id = -1;
    std::optional<SE3> T_w_c;
    float enhance_ms = 0, extract_ms = 0, track_ms = 0;
    float exposure_dn = 0, noise_dn = 0, gain = 0;
    int keypoints = 0, inliers = 0;
  };
  struct Snapshot;  // what the tracker copies for the encoder

 private:
  void encode_loop();
  // The encoder's: the state with the snapshot's map and frame, and its images, to the page.
  void publish(const Snapshot& s, const std::vector<FrameRecord>& history);
  std::shared_ptr<ViewState> state_;
  // The tracking thread's.
  std::vector<FrameRecord> pending_;  // not yet handed to the encoder
  std::unique_ptr<Snapshot> taking_;  // images copied by on_extracted, completed by on_frame
  cv::Mat raw_buffer_, enhanced_buffer_;  // written while !busy_, read by the encoder while busy_
  double last_copy_s_ = -1e9;
  double frame_ms_ = 0, frame_cpu_ms_ = 0;  // this frame's time so far
  Cost cost_;

  std::atomic<bool> busy_{false};  // a snapshot is with the encoder
  std::mutex mutex_;
  std::condition_variable wake_;
  std::unique_ptr<Snapshot> job_;  // the slot
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace darkslam::view
