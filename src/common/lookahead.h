// A one-job look-ahead: a job (the next frame's reading, enhancement and feature extraction)
// runs on a worker thread of its own while the caller works on the current one. One job at a
// time; get() waits for it and rethrows what it threw. The thread is kept for the whole run, so
// that per-thread buffers (OpenCV's, the enhancers') are not rebuilt for every frame.
#pragma once

#include <condition_variable>
#include <functional>
#include <future>
#include <mutex>
#include <optional>
#include <thread>

namespace darkslam {

template <class T>
class Lookahead {
 public:
  Lookahead() : worker_([this] { loop(); }) {}
  ~Lookahead() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    worker_.join();
  }
  Lookahead(const Lookahead&) = delete;
  Lookahead& operator=(const Lookahead&) = delete;

  // Starts `job` on the worker. The previous job's result must have been taken (get()).
  void start(std::function<T()> job) {
    std::packaged_task<T()> task(std::move(job));
    result_ = task.get_future();
    {
      std::lock_guard lock(mutex_);
      next_ = std::move(task);
    }
    wake_.notify_all();
  }
  bool running() const { return result_.valid(); }
  // The started job's result (waits for it); rethrows its exception.
  T get() { return result_.get(); }

 private:
  void loop() {
    for (;;) {
      std::packaged_task<T()> task;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || next_.has_value(); });
        if (!next_) return;  // stopped with nothing left to run
        task = std::move(*next_);
        next_.reset();
      }
      task();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<std::packaged_task<T()>> next_;
  bool stop_ = false;
  std::future<T> result_;
  std::thread worker_;  // last: started once the members it uses exist
};

}  // namespace darkslam
