// Where a run's frames come from: a dataset or live source, and the decorators that shape what
// the tracker sees (the frames to run on, blackouts, real-time arrival with dropping). Each
// decorator owns the source it wraps; next() is called from one thread at a time (the
// look-ahead's worker or the caller).
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/dataset.h"

namespace darkslam::pipeline {

// A frame and when it became available to the tracker.
struct SourceFrame {
  io::Frame frame;
  double due_s = 0;      // seconds after the first frame's timestamp
  // Run clock (seconds since the source was opened) when the decoded image was in memory: a
  // camera delivers decoded images, and a dataset's file decoding is not the pipeline's work.
  double arrival_s = 0;
  double read_ms = 0;  // reading and decoding the image from its file (0 for live sources)
};

// The run's clock: seconds since the run began (steady).
class RunClock {
 public:
  double elapsed_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame, or nullopt at the end (or once interrupted()).
  virtual std::optional<SourceFrame> next() = 0;
  // Frames delivered but not handed on (a live source's or the real-time pacing's drops).
  virtual size_t frames_dropped() const = 0;
  // Frames left to deliver when known (0: unknown, as for live sources).
  virtual size_t frames_expected() const = 0;
  // Blacked-out frames handed on (BlackoutSource).
  virtual size_t frames_blacked_out() const { return 0; }
  // Stops reading (a live source closes its device); next() then returns nullopt.
  virtual void close() = 0;
};

// A dataset from `start_frame` (seeking where the layout allows), at most `max_frames` (0: all).
class DatasetSource : public FrameSource {
 public:
  DatasetSource(std::unique_ptr<io::Dataset> dataset, const RunClock& clock, size_t start_frame = 0,
                size_t max_frames = 0);
  std::optional<SourceFrame> next() override;
  size_t frames_dropped() const override { return dataset_ ? dataset_->frames_dropped() : dropped_at_close_; }
  size_t frames_expected() const override;
  void close() override;
  const io::Dataset& dataset() const { return *dataset_; }

 private:
  std::unique_ptr<io::Dataset> dataset_;
  const RunClock& clock_;
  size_t start_frame_;
  size_t max_frames_;
  size_t size_ = 0;
  size_t dropped_at_close_ = 0;
  std::optional<int64_t> first_t_ns_;
};

// A span of frames replaced by black images, as when the lights go out: the robustness test of
// relocalization. Seconds from the first frame's timestamp.
struct Blackout {
  double start_s = 0;
  double end_s = 0;
};
// "START:SECONDS" -> Blackout; an empty string when valid, else what is wrong.
std::string parse_blackout(const std::string& text, Blackout* out);

class BlackoutSource : public FrameSource {
 public:
  BlackoutSource(std::unique_ptr<FrameSource> inner, std::vector<Blackout> blackouts);
  std::optional<SourceFrame> next() override;
  size_t frames_dropped() const override { return inner_->frames_dropped(); }
  size_t frames_expected() const override { return inner_->frames_expected(); }
  size_t frames_blacked_out() const override { return blacked_out_; }
  void close() override { inner_->close(); }

 private:
  std::unique_ptr<FrameSource> inner_;
  std::vector<Blackout> blackouts_;
  size_t blacked_out_ = 0;
};

// Frames arrive at their timestamps, as from a camera: next() waits for the frame's time, and a
// frame whose successor is already due (older than one period when asked for) is dropped, as a
// robot's camera driver would.
class RealtimeSource : public FrameSource {
 public:
  RealtimeSource(std::unique_ptr<FrameSource> inner, const RunClock& clock, double period_s);
  std::optional<SourceFrame> next() override;
  size_t frames_dropped() const override { return inner_->frames_dropped() + dropped_; }
  size_t frames_expected() const override { return inner_->frames_expected(); }
  size_t frames_blacked_out() const override { return inner_->frames_blacked_out(); }
  void close() override { inner_->close(); }

 private:
  std::unique_ptr<FrameSource> inner_;
  const RunClock& clock_;
  double period_s_;
  size_t dropped_ = 0;
};

}  // namespace darkslam::pipeline
