// Trajectory files (TUM, KITTI, EuRoC; detected and named formats, strict and lenient
// reading) and the state log (states.txt). The first byte picks the reader.
#include "fuzz_input.h"
#include "io/state_log.h"
#include "io/trajectory.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace darkslam;
  if (size < 1) return 0;
  const auto file = fuzz::scratch() / "trajectory.txt";
  fuzz::write_file(file, std::span(data + 1, size - 1));
  const int pick = data[0] % 8;
  fuzz::expect_clear_error_at_most([&] {
    switch (pick) {
      case 0: io::read_trajectory(file); break;
      case 1: io::read_trajectory(file, io::TrajectoryFormat::Tum); break;
      case 2: io::read_trajectory(file, io::TrajectoryFormat::Kitti); break;
      case 3: io::read_trajectory(file, io::TrajectoryFormat::Euroc); break;
      case 4: {
        io::TrajectoryReadOptions o;
        o.skip_nan_poses = true;
        o.allow_equal_timestamps = true;
        io::read_trajectory(file, io::TrajectoryFormat::Tum, o);
        break;
      }
      case 5: {
        const std::vector<int64_t> times = {0, 1000, 2000};
        io::read_trajectory(file, io::TrajectoryFormat::Kitti, &times);
        break;
      }
      default: io::read_state_log(file);
    }
  });
  return 0;
}
