// Worker (slam/worker.h): messages in order, pause acknowledged between messages, and an
// exception in the handler recorded instead of ending the process, with every wait returning.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "common/thread_priority.h"
#include "slam/worker.h"

namespace darkslam::slam {
namespace {

TEST(Worker, HandlesMessagesInOrderAndWaitsIdle) {
  Worker<int> w("test");
  std::vector<int> seen;
  w.start([&](int& m) { seen.push_back(m); });
  for (int i = 0; i < 100; ++i) w.post(i);
  w.wait_idle();
  EXPECT_FALSE(w.busy());
  ASSERT_EQ(seen.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(seen[i], i);
  EXPECT_FALSE(w.failure());
}

TEST(Worker, PauseHoldsTheThreadBetweenMessages) {
  Worker<int> w("test");
  std::atomic<int> handled{0};
  w.start([&](int&) { ++handled; });
  w.pause();
  EXPECT_TRUE(w.pause_requested());
  w.post(1);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(handled.load(), 0) << "paused: nothing handled";
  EXPECT_FALSE(w.wait_ready(std::chrono::steady_clock::now() + std::chrono::milliseconds(5)));
  w.resume();
  w.wait_idle();
  EXPECT_EQ(handled.load(), 1);
  EXPECT_TRUE(w.wait_ready(std::chrono::steady_clock::now() + std::chrono::seconds(5)));
}

TEST(Worker, AnExceptionIsRecordedAndEveryWaitReturns) {
  Worker<int> w("test");
  w.start([](int& m) {
    if (m == 3) throw std::runtime_error("bad message 3");
  });
  for (int i = 0; i < 10; ++i) w.post(i);
  w.wait_idle();  // returns: the thread is gone
  ASSERT_TRUE(w.failure());
  EXPECT_EQ(*w.failure(), "the test thread failed: bad message 3");
  EXPECT_EQ(w.queue_size(), 0u) << "the rest of the queue is dropped";
  w.post(11);
  EXPECT_EQ(w.queue_size(), 0u) << "a failed worker takes no messages";
  w.pause();  // returns at once
  w.resume();
  EXPECT_TRUE(w.wait_ready(std::chrono::steady_clock::now() + std::chrono::seconds(5)));
  w.stop();
}

TEST(Worker, ItsThreadRunsAtTheLowerPriorityItWasStartedWith) {
#ifndef __linux__
  GTEST_SKIP() << "per-thread priorities are Linux's";
#endif
  const int caller_nice = this_thread_nice();
  if (caller_nice > 14) GTEST_SKIP() << "the test runs at nice " << caller_nice << ": no room to lower a thread by 5";
  Worker<int> w("test");
  std::atomic<int> seen{-100};
  w.start([&](int&) { seen = this_thread_nice(); }, 5);
  w.post(0);
  w.wait_idle();
  EXPECT_EQ(seen.load(), caller_nice + 5) << "the worker's thread lowered its own priority";
  EXPECT_EQ(this_thread_nice(), caller_nice) << "and not the caller's";

  Worker<int> same("test");
  same.start([&](int&) { seen = this_thread_nice(); });
  same.post(0);
  same.wait_idle();
  EXPECT_EQ(seen.load(), caller_nice) << "0: the caller's priority";
}

}  // namespace
}  // namespace darkslam::slam
