#include <gtest/gtest.h>

#include "common/error.h"
#include "io/settings.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::io;

// An ORB-SLAM2 TUM1.yaml as distributed with ORB-SLAM2 (cv::FileStorage header and all).
static const char* kOrbSlam2Tum1 = R"(%YAML:1.0

#--------------------------------------------------------------------------------------------
# Camera Parameters. Adjust them!
#--------------------------------------------------------------------------------------------

# Camera calibration and distortion parameters (OpenCV)
Camera.fx: 517.306408
Camera.fy: 516.469215
Camera.cx: 318.643040
Camera.cy: 255.313989

Camera.k1: 0.262383
Camera.k2: -0.953104
Camera.p1: -0.005358
Camera.p2: 0.002628
Camera.k3: 1.163314

# Camera frames per second
Camera.fps: 30.0

# Color order of the images (0: BGR, 1: RGB. It is ignored if images are grayscale)
Camera.RGB: 1

#--------------------------------------------------------------------------------------------
# ORB Parameters
#--------------------------------------------------------------------------------------------

# ORB Extractor: Number of features per image
ORBextractor.nFeatures: 1000

# ORB Extractor: Scale factor between levels in the scale pyramid
ORBextractor.scaleFactor: 1.2

# ORB Extractor: Number of levels in the scale pyramid
ORBextractor.nLevels: 8

ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7

#--------------------------------------------------------------------------------------------
# Viewer Parameters
#--------------------------------------------------------------------------------------------
Viewer.KeyFrameSize: 0.05
Viewer.KeyFrameLineWidth: 1
Viewer.ViewpointF: 500
)";

TEST(Settings, ReadsOrbSlam2FileAsIs) {
  test::TempDir dir;
  test::write_file(dir / "TUM1.yaml", kOrbSlam2Tum1);
  const Settings s = Settings::load(dir / "TUM1.yaml");
  const auto cam = s.camera();
  ASSERT_TRUE(cam.has_value());
  EXPECT_DOUBLE_EQ(cam->fx, 517.306408);
  EXPECT_DOUBLE_EQ(cam->cy, 255.313989);
  EXPECT_DOUBLE_EQ(cam->k3, 1.163314);
  EXPECT_DOUBLE_EQ(cam->fps, 30.0);
  EXPECT_TRUE(cam->rgb);
  EXPECT_EQ(cam->width, 0);  // not in ORB-SLAM2's file: taken from the images
  EXPECT_EQ(s.integer("ORBextractor.nFeatures"), 1000);
  EXPECT_DOUBLE_EQ(s.number_or("ORBextractor.scaleFactor", 0), 1.2);
  EXPECT_EQ(s.integer("ORBextractor.nLevels"), 8);
  EXPECT_EQ(s.integer("ORBextractor.iniThFAST"), 20);
  EXPECT_EQ(s.integer("ORBextractor.minThFAST"), 7);
  EXPECT_DOUBLE_EQ(s.number_or("Viewer.ViewpointF", 0), 500.0);
}

TEST(Settings, SharedTumCameraFile) {
  DARKSLAM_REQUIRE_SHARED();
  const Settings s = Settings::load(test::shared_dir() / "data/tum_fr1_rpy/camera.yaml");
  const auto cam = s.camera();
  ASSERT_TRUE(cam.has_value());
  EXPECT_EQ(cam->width, 640);
  EXPECT_EQ(cam->height, 480);
  EXPECT_DOUBLE_EQ(cam->fx, 517.306408);
}

TEST(Settings, NestedOwnKeysAndDefaults) {
  test::TempDir dir;
  test::write_file(dir / "s.yaml", "Camera.fx: 500\nCamera.fy: 500\nCamera.cx: 320\nCamera.cy: 240\n"
                                   "DarkSLAM:\n  enhancer: sci:medium\n  seed: 3\n");
  const Settings s = Settings::load(dir / "s.yaml");
  EXPECT_EQ(s.string("DarkSLAM.enhancer").value(), "sci:medium");
  EXPECT_EQ(s.integer("DarkSLAM.seed").value(), 3);
  EXPECT_FALSE(s.has("ORBextractor.nFeatures"));
  EXPECT_FALSE(s.has("DarkSLAM.missing"));
}

TEST(Settings, BadValuesNameFileLineAndKey) {
  test::TempDir dir;
  test::write_file(dir / "s.yaml", "%YAML:1.0\nCamera.fx: 500\nCamera.fy: fast\nCamera.cx: 1\nCamera.cy: 1\n");
  try {
    Settings::load(dir / "s.yaml").camera();
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("s.yaml:3: Camera.fy: expected a number, got 'fast'"), std::string::npos)
        << e.what();
  }
  test::write_file(dir / "m.yaml", "Camera.fx: 500\nCamera.fy: 500\n");
  EXPECT_THROW(Settings::load(dir / "m.yaml").camera(), Error);
  test::write_file(dir / "o.yaml", "ORBextractor.nLevels: 0\n");
  try {
    Settings::load(dir / "o.yaml").fail_value("ORBextractor.nLevels", "an integer in [1, 32]");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("o.yaml:1: ORBextractor.nLevels: expected an integer in [1, 32], got '0'"),
              std::string::npos)
        << e.what();
  }
  test::write_file(dir / "y.yaml", "Camera.fx: [1, 2\n");
  EXPECT_THROW(Settings::load(dir / "y.yaml"), ParseError);
  EXPECT_THROW(Settings::load(dir / "none.yaml"), Error);
  // Found by fuzz_settings: a key that is itself a map escaped as a yaml-cpp exception.
  test::write_file(dir / "k.yaml", "Camera.fx: 500\n{a: 1}: 2\n");
  try {
    Settings::load(dir / "k.yaml");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("k.yaml:2: expected a plain key"), std::string::npos) << e.what();
  }
}
