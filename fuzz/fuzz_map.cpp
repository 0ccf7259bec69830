// The map file (--load-map). As for the vocabulary, the last four bytes are replaced by the
// CRC-32 the file would need (of bytes [8, size - 4)), so that the fuzzer reaches the parser.
#include <algorithm>
#include <cstring>
#include <vector>

#include "fuzz_input.h"
#include "geometry/camera.h"
#include "map/keyframe.h"
#include "map/map.h"
#include "map/map_io.h"
#include "place/vocabulary.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace darkslam;
  std::vector<uint8_t> bytes(data, data + size);
  fuzz::write_trailing_crc32(bytes, 24);
  // The camera the file says it was built for (payload offset 12: nine f64, then width and
  // height as u32), so that every seed passes the camera check; the shipped vocabulary, so that
  // maps built with it pass the vocabulary check and get bags of words.
  static const place::Vocabulary vocabulary =
      place::Vocabulary::load(std::filesystem::path(DARKSLAM_SOURCE_DIR) / "data/vocab/darkslam_k10_L5.dsv");
  constexpr size_t kCamera = 20 + 12;
  if (bytes.size() < kCamera + 9 * 8 + 8) return 0;
  double v[9];
  std::memcpy(v, bytes.data() + kCamera, sizeof v);
  uint32_t wh[2];
  std::memcpy(wh, bytes.data() + kCamera + sizeof v, sizeof wh);
  io::CameraParams p;
  p.fx = v[0], p.fy = v[1], p.cx = v[2], p.cy = v[3], p.k1 = v[4], p.k2 = v[5], p.p1 = v[6], p.p2 = v[7], p.k3 = v[8];
  p.width = static_cast<int>(wh[0]), p.height = static_cast<int>(wh[1]);
  fuzz::expect_clear_error_at_most([&] {
    const geometry::PinholeCamera camera(p);
    map::MapLoadOptions options;
    options.vocabulary = &vocabulary;
    options.compute_bow = [](map::KeyFrame& kf) {
      place::BowVector bow;
      feature::FeatureGroups groups;
      vocabulary.transform(kf.features().descriptors, std::max(0, vocabulary.depth() - 2), bow, groups);
      kf.set_bow(std::move(bow), std::move(groups));
    };
    const auto m = map::deserialize_map(bytes, "fuzz.dsm", camera, options);
    (void)m;
  });
  return 0;
}
