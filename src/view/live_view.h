// The live run's side of the viewer (`darkslam run --view`): a pipeline::FrameObserver whose
// on_frame, on the tracking thread, keeps each frame's pose, state, light and stage timings
// (a few hundred bytes) and, only while someone watches (ViewState::watched) and at most
// kMaxRateHz, copies the current map (under its lock, map::view_of), the frame's keypoints and
// its two images. A thread of its own turns that copy into the JSON and the JPEGs and publishes
// them; while it is busy the tracker copies nothing more.
#pragma once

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

  void on_frame(const pipeline::PreparedFrame& frame, const pipeline::FrameStep& step,
                const slam::System& system) override;

  // Time on_frame took on the tracking thread, summed over frames (with a copy, and without).
  struct Cost {
    size_t frames = 0, copies = 0;
    double ms = 0, copy_ms = 0;  // all frames; the frames that copied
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
  std::shared_ptr<ViewState> state_;
  std::vector<FrameRecord> pending_;  // tracker's, not yet handed to the encoder
  double last_copy_s_ = -1e9;
  Cost cost_;

  std::mutex mutex_;
  std::condition_variable wake_;
  std::unique_ptr<Snapshot> job_;  // the slot: at most one copy waits
  bool busy_ = false, stop_ = false;
  std::thread thread_;
};

}  // namespace darkslam::view
