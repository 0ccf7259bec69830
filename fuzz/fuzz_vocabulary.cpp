// The vocabulary file (.dsv). The input's last four bytes are replaced by the CRC-32 the file
// would need (of bytes [8, size - 4), as the writer computes it), so that the fuzzer reaches
// the parser behind the checksum; a file shorter than the preamble is passed as it is.
#include <algorithm>
#include <vector>

#include "fuzz_input.h"
#include "place/vocabulary.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace darkslam;
  std::vector<uint8_t> bytes(data, data + size);
  fuzz::write_trailing_crc32(bytes, 16);
  fuzz::expect_clear_error_at_most([&] {
    const place::Vocabulary v = place::Vocabulary::deserialize(bytes, "fuzz.dsv");
    (void)v.summary();
    // A loaded tree must quantize any descriptor: a few fixed ones, every level grouping.
    cv::Mat d(4, 32, CV_8U);
    for (int r = 0; r < d.rows; ++r)
      for (int c = 0; c < 32; ++c) d.at<uint8_t>(r, c) = static_cast<uint8_t>(r * 85 + c * 7);
    place::BowVector bow;
    feature::FeatureGroups groups;
    v.transform(d, std::max(0, v.depth() - 2), bow, groups);
    (void)v.score(bow, bow);
  });
  return 0;
}
