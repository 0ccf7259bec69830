// One background thread working through a queue of messages: the machinery local mapping and
// loop closing share (queue, stop, pause, idle, exception capture), written once.
//
// post() queues a message for the handler; stop() lets the thread finish its queue and joins
// it. pause() blocks until the thread stands between messages with an empty queue and keeps it
// there until every pause() has its resume() (ORB-SLAM2's RequestStop / Release). An exception
// that escapes the handler is caught on the thread: the worker records its message, drops its
// queue and stops; failure() reports it, and every wait returns instead of waiting for a
// thread that is gone. For tests, DARKSLAM_INJECT_FAULT=NAME:N makes the worker named NAME
// throw before its Nth message (1-based).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "common/thread_priority.h"

namespace darkslam::slam {

template <typename Message>
class Worker {
 public:
  using Handler = std::function<void(Message&)>;

  explicit Worker(std::string name) : name_(std::move(name)), fault_at_(injected_fault(name_)) {}
  ~Worker() { stop(); }
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  const std::string& name() const { return name_; }
  // Starts the thread (once); `handler` runs on it for every message. The thread first adds
  // `nice_increment` to its nice value (common/thread_priority.h; best effort).
  void start(Handler handler, int nice_increment = 0) {
    if (thread_.joinable()) return;
    handler_ = std::move(handler);
    {
      std::lock_guard lock(mutex_);
      stop_requested_ = false;
      running_ = true;
    }
    thread_ = std::thread([this, nice_increment] {
      lower_this_thread_priority(nice_increment);
      run();
    });
  }
  bool threaded() const { return thread_.joinable(); }

  // Queues a message; dropped once the worker has failed.
  void post(Message m) {
    {
      std::lock_guard lock(mutex_);
      if (failure_) return;
      queue_.push_back(std::move(m));
      busy_ = true;
    }
    work_cv_.notify_one();
  }
  size_t queue_size() const {
    std::lock_guard lock(mutex_);
    return queue_.size();
  }
  // A message is queued or being handled.
  bool busy() const { return busy_.load(); }
  bool pause_requested() const { return pause_requests_.load() > 0; }

  // Blocks until the queue is empty and nothing is being handled (or the thread is gone).
  void wait_idle() {
    std::unique_lock lock(mutex_);
    idle_cv_.wait(lock, [this] { return (queue_.empty() && !processing_) || !running_; });
  }
  // Blocks until neither busy nor asked to pause (true), or `deadline` (false).
  bool wait_ready(std::chrono::steady_clock::time_point deadline) {
    std::unique_lock lock(mutex_);
    return idle_cv_.wait_until(lock, deadline, [this] { return (!busy_ && pause_requests_ == 0) || !running_; });
  }

  void pause() {
    std::unique_lock lock(mutex_);
    ++pause_requests_;
    work_cv_.notify_all();
    pause_cv_.wait(lock, [this] { return paused_ || !running_; });
  }
  void resume() {
    {
      std::lock_guard lock(mutex_);
      if (pause_requests_ > 0) --pause_requests_;
    }
    work_cv_.notify_all();
    idle_cv_.notify_all();
  }

  // Lets the thread finish its queue, then joins it.
  void stop() {
    {
      std::lock_guard lock(mutex_);
      stop_requested_ = true;
    }
    work_cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  // What the handler threw, prefixed with the worker's name; nullopt while all is well.
  std::optional<std::string> failure() const {
    std::lock_guard lock(mutex_);
    return failure_;
  }

 private:
  static int injected_fault(const std::string& name) {
    const char* env = std::getenv("DARKSLAM_INJECT_FAULT");
    if (!env) return 0;
    const std::string spec(env);
    const auto colon = spec.find(':');
    if (colon == std::string::npos || spec.substr(0, colon) != name) return 0;
    return std::atoi(spec.c_str() + colon + 1);
  }

  void run() {
    for (;;) {
      Message m;
      {
        std::unique_lock lock(mutex_);
        work_cv_.wait(lock, [this] { return stop_requested_ || !queue_.empty() || pause_requests_ > 0; });
        if (queue_.empty() && stop_requested_) break;
        if (queue_.empty()) {
          // Asked to pause with nothing queued: acknowledge and wait for resume().
          paused_ = true;
          pause_cv_.notify_all();
          work_cv_.wait(lock, [this] { return pause_requests_ == 0 || stop_requested_; });
          paused_ = false;
          continue;
        }
        m = std::move(queue_.front());
        queue_.pop_front();
        processing_ = true;
      }
      if (!handle(m)) break;
      {
        std::lock_guard lock(mutex_);
        processing_ = false;
        if (queue_.empty()) busy_ = false;
      }
      idle_cv_.notify_all();
    }
    {
      std::lock_guard lock(mutex_);
      running_ = false;
      processing_ = false;
      busy_ = false;
    }
    pause_cv_.notify_all();
    idle_cv_.notify_all();
  }

  // False when the handler threw: the failure is recorded and the queue dropped.
  bool handle(Message& m) {
    try {
      if (fault_at_ > 0 && ++handled_ == fault_at_) {
        throw std::runtime_error("injected fault (DARKSLAM_INJECT_FAULT=" + name_ + ":" + std::to_string(fault_at_) + ")");
      }
      handler_(m);
      return true;
    } catch (const std::exception& e) {
      record_failure(e.what());
    } catch (...) {
      record_failure("an exception that is not a std::exception");
    }
    return false;
  }

  void record_failure(const std::string& what) {
    std::lock_guard lock(mutex_);
    failure_ = "the " + name_ + " thread failed: " + what;
    queue_.clear();
  }

  const std::string name_;
  const int fault_at_;
  int handled_ = 0;  // this thread only
  Handler handler_;
  mutable std::mutex mutex_;
  std::condition_variable work_cv_, idle_cv_, pause_cv_;
  std::deque<Message> queue_;
  bool stop_requested_ = false;
  bool running_ = false;
  bool processing_ = false;
  bool paused_ = false;
  std::atomic<bool> busy_{false};
  std::atomic<int> pause_requests_{0};
  std::optional<std::string> failure_;
  std::thread thread_;
};

}  // namespace darkslam::slam
