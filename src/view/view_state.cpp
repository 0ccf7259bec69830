#include "view/view_state.h"

namespace darkslam::view {
namespace {

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

ViewState::ViewState() { current_.json = std::make_shared<const std::string>("{}"); }

void ViewState::publish(std::string json, Bytes raw_jpeg, Bytes enhanced_jpeg) {
  auto text = std::make_shared<const std::string>(std::move(json));
  {
    std::lock_guard lock(mutex_);
    ++current_.version;
    current_.json = std::move(text);
    if (raw_jpeg) current_.raw_jpeg = std::move(raw_jpeg);
    if (enhanced_jpeg) current_.enhanced_jpeg = std::move(enhanced_jpeg);
  }
  changed_.notify_all();
}

Published ViewState::current() const {
  std::lock_guard lock(mutex_);
  return current_;
}

Published ViewState::wait_newer(uint64_t seen, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout, [&] { return closed_ || current_.version > seen; });
  return current_;
}

void ViewState::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

bool ViewState::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

bool ViewState::watched(std::chrono::steady_clock::duration recent) const {
  if (streams_.load(std::memory_order_relaxed) > 0) return true;
  const int64_t last = last_request_ns_.load(std::memory_order_relaxed);
  return last != 0 && now_ns() - last < std::chrono::duration_cast<std::chrono::nanoseconds>(recent).count();
}

void ViewState::requested() { last_request_ns_.store(now_ns(), std::memory_order_relaxed); }

}  // namespace darkslam::view
