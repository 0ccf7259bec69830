#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "io/atomic_file.h"
#include "io/text.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using namespace darkslam::io;

TEST(AtomicFile, NothingVisibleUntilCommit) {
  test::TempDir dir;
  const fs::path target = dir / "sub" / "out.txt";
  {
    AtomicFile f(target);
    f.stream() << "partial";
    EXPECT_FALSE(fs::exists(target));
    // Destroyed without commit: as if the program stopped half-way.
  }
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(dir / "sub"));
  write_text_atomic(target, "complete\n");
  EXPECT_EQ(read_file(target), "complete\n");
  write_text_atomic(target, "replaced\n");
  EXPECT_EQ(read_file(target), "replaced\n");
}

TEST(AtomicFile, ImagesAndErrors) {
  test::TempDir dir;
  write_image_atomic(dir / "a.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(7)));
  EXPECT_TRUE(fs::exists(dir / "a.png"));
  EXPECT_THROW(write_image_atomic(dir / "a.unknownext", cv::Mat(4, 4, CV_8UC1)), Error);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
  test::write_file(dir / "file", "x");
  EXPECT_THROW(write_text_atomic(dir / "file" / "inside.txt", "x"), Error);
}
