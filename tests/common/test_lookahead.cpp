#include "common/lookahead.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

using darkslam::Lookahead;

TEST(Lookahead, RunsEachJobOnTheSameOtherThreadAndReturnsItsResult) {
  Lookahead<std::thread::id> look;
  look.start([] { return std::this_thread::get_id(); });
  const auto first = look.get();
  EXPECT_NE(first, std::this_thread::get_id());
  for (int i = 0; i < 20; ++i) {
    look.start([] { return std::this_thread::get_id(); });
    EXPECT_EQ(look.get(), first);
  }
}

TEST(Lookahead, JobsRunWhileTheCallerWorks) {
  Lookahead<int> look;
  std::promise<void> caller_ready;
  auto ready = caller_ready.get_future().share();
  // The job waits for the caller: it can only finish if it runs concurrently with it.
  look.start([ready] {
    ready.wait();
    return 7;
  });
  caller_ready.set_value();
  EXPECT_EQ(look.get(), 7);
}

TEST(Lookahead, AJobsExceptionReachesTheCaller) {
  Lookahead<int> look;
  look.start([]() -> int { throw std::runtime_error("frame 12: bad image"); });
  EXPECT_THROW(
      {
        try {
          look.get();
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "frame 12: bad image");
          throw;
        }
      },
      std::runtime_error);
  look.start([] { return 3; });  // still usable
  EXPECT_EQ(look.get(), 3);
}

TEST(Lookahead, DestroyedWithAJobRunningWaitsForIt) {
  std::atomic<bool> done{false};
  {
    Lookahead<int> look;
    look.start([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      done = true;
      return 0;
    });
  }
  EXPECT_TRUE(done);
}
