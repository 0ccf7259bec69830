#include <gtest/gtest.h>

#include "common/error.h"
#include "io/text.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::io;

TEST(Timestamps, DecimalSecondsAreExact) {
  int64_t t = 0;
  ASSERT_TRUE(parse_seconds_ns("1305031229.528748", t));
  EXPECT_EQ(t, 1305031229528748000LL);
  ASSERT_TRUE(parse_seconds_ns("12", t));
  EXPECT_EQ(t, 12000000000LL);
  ASSERT_TRUE(parse_seconds_ns("1.036224e-01", t));  // KITTI times.txt
  EXPECT_EQ(t, 103622400LL);
  ASSERT_TRUE(parse_seconds_ns("0.1234567894", t));
  EXPECT_EQ(t, 123456789LL);
  EXPECT_FALSE(parse_seconds_ns("12a", t));
  EXPECT_FALSE(parse_seconds_ns("", t));
  EXPECT_FALSE(parse_seconds_ns("nan", t));
  // Found by fuzz_datasets: ten digits of seconds beyond what int64 nanoseconds hold (year
  // 2262) overflowed; they are refused, as the same value in scientific notation was.
  EXPECT_FALSE(parse_seconds_ns("9305031229.528748", t));
  EXPECT_FALSE(parse_seconds_ns("-9305031229", t));
  ASSERT_TRUE(parse_seconds_ns("9223372035.5", t));
  EXPECT_EQ(t, 9223372035500000000LL);
}

TEST(Timestamps, FormatRoundTrips) {
  EXPECT_EQ(format_seconds(1305031229528748000LL), "1305031229.528748");
  EXPECT_EQ(format_seconds(1403636579763555584LL), "1403636579.763555584");
  EXPECT_EQ(format_seconds(0), "0.000000");
  for (int64_t t : {1LL, 999999999LL, 1403636579763555584LL, 50000000LL}) {
    int64_t back = 0;
    ASSERT_TRUE(parse_seconds_ns(format_seconds(t), back));
    EXPECT_EQ(back, t);
  }
}

TEST(LineReader, SkipsCommentsAndReportsLineNumbers) {
  test::TempDir dir;
  test::write_file(dir / "a.txt", "# header\n\n1 2\r\n  # indented comment\nbad\n");
  LineReader r(dir / "a.txt");
  std::string line;
  ASSERT_TRUE(r.next(line));
  EXPECT_EQ(line, "1 2");
  EXPECT_EQ(r.line_number(), 3u);
  ASSERT_TRUE(r.next(line));
  EXPECT_EQ(r.line_number(), 5u);
  try {
    r.to_double(line, "tx");
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 5u);
    EXPECT_NE(std::string(e.what()).find("a.txt:5: expected a number for tx, got 'bad'"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(r.next(line));
}

TEST(LineReader, SplitsOnWhitespaceAndCommas) {
  const auto f = LineReader::split("1403636579763555584,  a.png", true);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0], "1403636579763555584");
  EXPECT_EQ(f[1], "a.png");
  EXPECT_EQ(LineReader::split("a,b c", false).size(), 2u);
}

TEST(LineReader, MissingFileIsAClearError) {
  try {
    LineReader r("/nonexistent/dir/rgb.txt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not found: /nonexistent/dir/rgb.txt"), std::string::npos);
  }
}
