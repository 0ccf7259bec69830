// ORB-SLAM2 settings files read as they are (cv::FileStorage "%YAML:1.0" header included), plus
// our own keys in the same file. Keys are flat dotted names as in ORB-SLAM2 ("Camera.fx");
// nested maps are flattened to the same form, so "DarkSLAM: {enhancer: sci}" is "DarkSLAM.enhancer".
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace darkslam::io {

// Pinhole intrinsics with radial-tangential distortion (OpenCV order k1 k2 p1 p2 k3).
struct CameraParams {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  int width = 0, height = 0;  // 0: not given (taken from the images)
  double fps = 0;             // 0: not given
  bool rgb = true;            // Camera.RGB: colour order of raw input (1 RGB, 0 BGR)
};

class Settings {
 public:
  Settings() = default;
  // Throws ParseError with file:line for malformed YAML or a key of the wrong type.
  static Settings load(const std::filesystem::path& file);

  const std::filesystem::path& source() const { return source_; }
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  std::vector<std::string> keys() const;          // every key, sorted
  size_t line(const std::string& key) const;      // 1-based line in the file; 0: set() or absent
  // Typed lookups; a present key of the wrong type is an error naming file, line and key.
  std::optional<double> number(const std::string& key) const;
  std::optional<int> integer(const std::string& key) const;
  std::optional<std::string> string(const std::string& key) const;
  double number_or(const std::string& key, double fallback) const { return number(key).value_or(fallback); }
  int integer_or(const std::string& key, int fallback) const { return integer(key).value_or(fallback); }

  // Camera.* keys; nullopt when Camera.fx is absent. Errors on incomplete or invalid values.
  std::optional<CameraParams> camera() const;
  // (ORBextractor.* keys: feature::OrbExtractorOptions::option_table().)

  // Sets a value as if read from the file (used by tests and command-line overrides).
  void set(const std::string& key, const std::string& value);

  // Throws for a present key whose value is not what is expected: "FILE:LINE: KEY: expected
  // EXPECTED, got 'VALUE'" (ParseError; a plain Error for values set() without a line).
  [[noreturn]] void fail_value(const std::string& key, const std::string& expected) const;

 private:
  struct Entry {
    std::string text;
    size_t line = 0;
  };
  std::filesystem::path source_;
  std::map<std::string, Entry> values_;
};

// One line per used value, for the start-up echo of a run's configuration.
std::string describe(const CameraParams& camera);

}  // namespace darkslam::io
