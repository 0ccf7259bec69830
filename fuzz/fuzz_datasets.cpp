// The dataset lists: TUM's rgb.txt, EuRoC's cam0/data.csv and KITTI's times.txt and calib.txt,
// one chosen by the first byte; the rest of the input is the file. Opening a dataset reads and
// validates the list (the images are read only when frames are asked for).
#include <string>

#include "fuzz_input.h"
#include "io/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace darkslam;
  if (size < 1) return 0;
  const std::span<const uint8_t> file(data + 1, size - 1);
  const auto root = fuzz::scratch() / "dataset";
  std::filesystem::remove_all(root);
  switch (data[0] % 4) {
    case 0:
      fuzz::write_file(root / "rgb.txt", file);
      fuzz::expect_clear_error_at_most([&] { io::open_tum(root, {}); });
      break;
    case 1:
      fuzz::write_file(root / "mav0" / "cam0" / "data.csv", file);
      fuzz::expect_clear_error_at_most([&] { io::open_euroc(root, {}); });
      break;
    case 2:
      fuzz::write_file(root / "times.txt", file);
      fuzz::expect_clear_error_at_most([&] { io::open_kitti(root, {}); });
      break;
    default: {
      // calib.txt with a valid one-frame times.txt.
      static const std::string times = "0.0\n";
      fuzz::write_file(root / "times.txt", std::span(reinterpret_cast<const uint8_t*>(times.data()), times.size()));
      fuzz::write_file(root / "calib.txt", file);
      fuzz::expect_clear_error_at_most([&] { io::open_kitti(root, {}); });
    }
  }
  return 0;
}
