// Line-oriented text parsing with file:line error messages.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace darkslam::io {

// Reads a text file line by line, skipping blank lines and lines starting with '#'.
class LineReader {
 public:
  explicit LineReader(const std::filesystem::path& file);
  // Next content line (trailing '\r' removed); false at the end of the file.
  bool next(std::string& line);
  size_t line_number() const { return line_number_; }
  const std::filesystem::path& file() const { return file_; }
  // Throws ParseError "FILE:LINE: what".
  [[noreturn]] void fail(const std::string& what) const;

  // Splits on whitespace, and also on commas when `commas` is true; empty fields are dropped.
  static std::vector<std::string_view> split(std::string_view line, bool commas);

  double to_double(std::string_view field, std::string_view what) const;
  int64_t to_int64(std::string_view field, std::string_view what) const;
  // Decimal seconds ("1305031229.528748", "12", "1.5e-3") to integer nanoseconds; plain
  // decimals are converted exactly, without a round trip through double.
  int64_t to_seconds_ns(std::string_view field, std::string_view what) const;

 private:
  std::filesystem::path file_;
  std::ifstream in_;
  size_t line_number_ = 0;
};

// Exact conversion of decimal seconds text to nanoseconds; false when `text` is not a number.
bool parse_seconds_ns(std::string_view text, int64_t& t_ns);
// Seconds with at least 6 decimals and up to 9, exact for any nanosecond count.
std::string format_seconds(int64_t t_ns);
inline double ns_to_s(int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }

// Whole file into a string; Error naming the file when it cannot be read.
std::string read_file(const std::filesystem::path& file);
// Error "<what> not found: PATH" unless `path` exists.
void require_exists(const std::filesystem::path& path, std::string_view what);

}  // namespace darkslam::io
