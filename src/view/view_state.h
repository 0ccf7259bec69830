// What the viewer's page shows, owned here and handed to the HTTP server's threads: the state
// as JSON text (the schema is the page's, data/viewer/viewer.js) and the current frame's two
// JPEG images, with a version that counts updates. Writers publish a whole new state; readers
// take shared pointers to immutable text, so the lock is held only to swap or copy pointers.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace darkslam::view {

using Bytes = std::shared_ptr<const std::string>;

struct Published {
  uint64_t version = 0;
  Bytes json;                  // the state
  Bytes raw_jpeg, enhanced_jpeg;  // the current frame (null: none)
};

class ViewState {
 public:
  ViewState();
  // Replaces the state (and the images when given); wakes the event streams.
  void publish(std::string json, Bytes raw_jpeg = nullptr, Bytes enhanced_jpeg = nullptr);
  Published current() const;
  // Waits until the version is newer than `seen` or `timeout` passes; the current state.
  Published wait_newer(uint64_t seen, std::chrono::milliseconds timeout) const;
  // Wakes every waiter for good (the server is stopping).
  void close();
  bool closed() const;

  // Whether anyone looks: an event stream is open, or the state was asked for in the last
  // `recent` (a page polling /state.json, a test). Lock-free: the tracker asks every frame.
  bool watched(std::chrono::steady_clock::duration recent = std::chrono::seconds(2)) const;
  void stream_opened() { ++streams_; }
  void stream_closed() { --streams_; }
  void requested();  // a /state.json request

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  Published current_;
  bool closed_ = false;
  std::atomic<int> streams_{0};
  std::atomic<int64_t> last_request_ns_{0};
};

}  // namespace darkslam::view
