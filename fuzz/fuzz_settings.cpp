// ORB-SLAM2 settings files: parsed (cv::FileStorage YAML with the "%YAML:1.0" header, or plain
// YAML), then every value the system reads from them: the camera, the extractor and the SLAM
// options, validated.
#include "fuzz_input.h"
#include "feature/orb_extractor.h"
#include "geometry/camera.h"
#include "io/settings.h"
#include "slam/options.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace darkslam;
  const auto file = fuzz::scratch() / "settings.yaml";
  fuzz::write_file(file, std::span(data, size));
  fuzz::expect_clear_error_at_most([&] {
    const io::Settings s = io::Settings::load(file);
    if (const auto c = s.camera()) {
      const geometry::PinholeCamera camera(*c);
      (void)camera;
    }
    (void)feature::OrbExtractorOptions::from(s);
    const slam::SlamOptions o = slam::SlamOptions::from(s);
    (void)o.describe();
  });
  return 0;
}
