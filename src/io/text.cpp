#include "io/text.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.h"

namespace darkslam::io {

LineReader::LineReader(const std::filesystem::path& file) : file_(file) {
  require_exists(file, "file");
  if (std::filesystem::is_directory(file)) fail("is a directory, expected a text file");
  in_.open(file);
  if (!in_) throw Error(fmt::format("cannot open {} for reading", file.string()));
}

bool LineReader::next(std::string& line) {
  while (std::getline(in_, line)) {
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    return true;
  }
  if (in_.bad()) fail("read error");
  return false;
}

void LineReader::fail(const std::string& what) const { throw ParseError(file_, line_number_, what); }

std::vector<std::string_view> LineReader::split(std::string_view line, bool commas) {
  std::vector<std::string_view> fields;
  size_t i = 0;
  auto is_sep = [commas](char c) { return c == ' ' || c == '\t' || (commas && c == ','); };
  while (i < line.size()) {
    while (i < line.size() && is_sep(line[i])) ++i;
    size_t j = i;
    while (j < line.size() && !is_sep(line[j])) ++j;
    if (j > i) fields.push_back(line.substr(i, j - i));
    i = j;
  }
  return fields;
}

double LineReader::to_double(std::string_view field, std::string_view what) const {
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (ec != std::errc() || ptr != field.data() + field.size() || !std::isfinite(value)) {
    fail(fmt::format("expected a number for {}, got '{}'", what, field));
  }
  return value;
}

int64_t LineReader::to_int64(std::string_view field, std::string_view what) const {
  int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (ec != std::errc() || ptr != field.data() + field.size()) {
    fail(fmt::format("expected an integer for {}, got '{}'", what, field));
  }
  return value;
}

int64_t LineReader::to_seconds_ns(std::string_view field, std::string_view what) const {
  int64_t t_ns = 0;
  if (!parse_seconds_ns(field, t_ns)) {
    fail(fmt::format("expected a timestamp in seconds for {}, got '{}'", what, field));
  }
  return t_ns;
}

bool parse_seconds_ns(std::string_view text, int64_t& t_ns) {
  if (text.empty()) return false;
  // Plain decimal: [-]digits[.digits] converted exactly.
  bool negative = false;
  std::string_view s = text;
  if (s.front() == '-' || s.front() == '+') {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  const size_t dot = s.find('.');
  const std::string_view int_part = s.substr(0, dot);
  const std::string_view frac_part = dot == std::string_view::npos ? "" : s.substr(dot + 1);
  auto all_digits = [](std::string_view v) {
    for (char c : v)
      if (c < '0' || c > '9') return false;
    return true;
  };
  if (!int_part.empty() && all_digits(int_part) && all_digits(frac_part) && int_part.size() <= 10) {
    int64_t sec = 0;
    for (char c : int_part) sec = sec * 10 + (c - '0');
    int64_t frac = 0;
    for (size_t i = 0; i < 9; ++i) frac = frac * 10 + (i < frac_part.size() ? frac_part[i] - '0' : 0);
    // Round half up on the tenth digit (sub-nanosecond digits are rare and meaningless).
    if (frac_part.size() > 9 && frac_part[9] >= '5') ++frac;
    // 9223372036 s is the most an int64 of nanoseconds holds (year 2262).
    if (sec > std::numeric_limits<int64_t>::max() / 1'000'000'000 - 1) return false;
    t_ns = sec * 1'000'000'000 + frac;
    if (negative) t_ns = -t_ns;
    return true;
  }
  // Anything else (scientific notation, as in KITTI times.txt) goes through double.
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value)) return false;
  if (std::fabs(value) > 9.2e9) return false;
  t_ns = static_cast<int64_t>(std::llround(value * 1e9));
  return true;
}

std::string format_seconds(int64_t t_ns) {
  const bool negative = t_ns < 0;
  const uint64_t a = negative ? static_cast<uint64_t>(-t_ns) : static_cast<uint64_t>(t_ns);
  std::string frac = fmt::format("{:09d}", a % 1'000'000'000ULL);
  while (frac.size() > 6 && frac.back() == '0') frac.pop_back();
  return fmt::format("{}{}.{}", negative ? "-" : "", a / 1'000'000'000ULL, frac);
}

std::string read_file(const std::filesystem::path& file) {
  require_exists(file, "file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot open {} for reading", file.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void require_exists(const std::filesystem::path& path, std::string_view what) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(fmt::format("{} not found: {}", what, path.string()));
}

}  // namespace darkslam::io
