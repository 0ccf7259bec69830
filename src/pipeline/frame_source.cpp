#include "pipeline/frame_source.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <thread>

#include "common/interrupt.h"

namespace darkslam::pipeline {

DatasetSource::DatasetSource(std::unique_ptr<io::Dataset> dataset, const RunClock& clock, size_t start_frame,
                             size_t max_frames)
    : dataset_(std::move(dataset)), clock_(clock), start_frame_(start_frame), max_frames_(max_frames) {
  size_ = dataset_->size();
  if (start_frame_ == 0) return;
  if (auto* list = dynamic_cast<io::ImageListDataset*>(dataset_.get())) {
    list->seek(start_frame_);
  } else {
    for (size_t i = 0; i < start_frame_ && dataset_->next(); ++i) {
    }
  }
}

size_t DatasetSource::frames_expected() const {
  const size_t available = size_ > start_frame_ ? size_ - start_frame_ : 0;
  return max_frames_ ? std::min(max_frames_, available) : available;
}

std::optional<SourceFrame> DatasetSource::next() {
  if (!dataset_ || interrupted()) return std::nullopt;
  const double read_start_s = clock_.elapsed_s();
  auto frame = dataset_->next();
  const double arrival_s = clock_.elapsed_s();  // for a live source, next() waited for the camera
  if (!frame || (max_frames_ && frame->index >= start_frame_ + max_frames_)) return std::nullopt;
  if (!first_t_ns_) first_t_ns_ = frame->t_ns;
  SourceFrame f;
  f.due_s = static_cast<double>(frame->t_ns - *first_t_ns_) * 1e-9;
  f.arrival_s = arrival_s;
  if (dataset_->kind() != io::DatasetKind::Live) f.read_ms = 1000.0 * (arrival_s - read_start_s);
  f.frame = std::move(*frame);
  return f;
}

void DatasetSource::close() {
  if (!dataset_) return;
  dropped_at_close_ = dataset_->frames_dropped();
  dataset_.reset();
}

std::string parse_blackout(const std::string& text, Blackout* out) {
  const auto colon = text.find(':');
  double start = 0, duration = 0;
  try {
    if (colon == std::string::npos) throw std::invalid_argument(text);
    size_t n1 = 0, n2 = 0;
    start = std::stod(text.substr(0, colon), &n1);
    duration = std::stod(text.substr(colon + 1), &n2);
    if (n1 != colon || n2 != text.size() - colon - 1) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    return fmt::format("--blackout expects START:SECONDS (two numbers, e.g. 8:2), got '{}'", text);
  }
  if (!(start >= 0) || !(duration > 0)) return fmt::format("--blackout {}: START must be >= 0 and SECONDS > 0", text);
  if (out) *out = {start, start + duration};
  return {};
}

BlackoutSource::BlackoutSource(std::unique_ptr<FrameSource> inner, std::vector<Blackout> blackouts)
    : inner_(std::move(inner)), blackouts_(std::move(blackouts)) {}

std::optional<SourceFrame> BlackoutSource::next() {
  auto f = inner_->next();
  if (!f) return f;
  const double t = f->due_s;
  if (std::any_of(blackouts_.begin(), blackouts_.end(), [t](const Blackout& b) { return t >= b.start_s && t < b.end_s; })) {
    f->frame.image = cv::Mat::zeros(f->frame.image.size(), f->frame.image.type());
    ++blacked_out_;
  }
  return f;
}

RealtimeSource::RealtimeSource(std::unique_ptr<FrameSource> inner, const RunClock& clock, double period_s)
    : inner_(std::move(inner)), clock_(clock), period_s_(period_s) {}

std::optional<SourceFrame> RealtimeSource::next() {
  for (;;) {
    auto f = inner_->next();
    if (!f) return f;
    const double now_s = clock_.elapsed_s();
    if (now_s > f->due_s + period_s_) {
      ++dropped_;  // its successor has arrived already
      continue;
    }
    if (now_s < f->due_s) std::this_thread::sleep_for(std::chrono::duration<double>(f->due_s - now_s));
    f->arrival_s = std::max(f->arrival_s, f->due_s);
    return f;
  }
}

}  // namespace darkslam::pipeline
