// Threaded runs whose outcome depends on the two cores being theirs: local mapping in its own
// thread must keep up with tracking, so these tests run alone (SERIAL in CMakeLists.txt). Under
// ctest -j2 beside another SLAM test, the mapping thread got half a core and tracking was lost at
// the first corner (a second map; CI, 2026-12-18).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "io/text.h"
#include "support/test_support.h"

using namespace darkslam;

namespace {
std::string exe() { return test::darkslam_exe().string(); }
}  // namespace

// A camera looking ahead along the room's rectangle turns 90 degrees at each corner; the points
// of the keyframes made in the turn must exist before the next frames need them. With local
// mapping in its thread and frames taken as fast as the tracker goes, mapping fell behind and
// tracking was lost at the first corner (31-42% of 180 frames tracked on seeds 1-3); taking
// frames at their timestamps' pace while mapping works tracks 93-95%.
TEST(RunCli, OfflineThreadedRunKeepsMappingInStepThroughTurns) {
  test::TempDir dir;
  const std::string seq = (dir / "forward").string();
  auto r = test::run_command(exe() + " render --scene room --trajectory rectangle --gaze forward --laps 1 --frames 400 "
                             "--preset bright --seed 2 --quiet --out " + seq);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(exe() + " run --dataset " + seq + " --no-loop-closing --max-frames 180 --seed 2 -q --out " +
                        (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(io::read_file(dir / "out" / "summary.json"));
  EXPECT_EQ(j["maps"].get<int>(), 1) << r.output;
  EXPECT_GE(j["frames_tracked"].get<int>(), 135) << "of 180, through two corners (frames 46-70 and 130-154)\n" << r.output;
  // The waits are reported on their own, not as frame time.
  EXPECT_EQ(j["timing_ms"]["pace_wait"]["count"].get<int>(), 180);
  EXPECT_GT(j["timing_ms"]["pace_wait"]["mean"].get<double>(), 0.0);
}
