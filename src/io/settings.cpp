#include "io/settings.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>

#include "common/error.h"
#include "io/text.h"

namespace darkslam::io {

namespace {

// cv::FileStorage writes "%YAML:1.0", which is not a valid YAML directive; blank it out but keep
// the line so that line numbers in messages match the file.
std::string strip_opencv_directive(std::string text) {
  if (text.rfind("%YAML", 0) == 0) text[0] = '#';
  return text;
}

void flatten(const std::filesystem::path& file, const YAML::Node& node, const std::string& prefix,
             std::map<std::string, std::pair<std::string, size_t>>& out) {
  for (const auto& kv : node) {
    const size_t line = static_cast<size_t>(kv.first.Mark().line + 1);
    if (!kv.first.IsScalar()) throw ParseError(file, line, "expected a plain key (a name), got a map or a list");
    const std::string key = prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>();
    const YAML::Node& value = kv.second;
    if (value.IsMap()) {
      flatten(file, value, key, out);
    } else if (value.IsScalar()) {
      out[key] = {value.as<std::string>(), line};
    } else {
      // Sequences and OpenCV matrices are kept as YAML text (our own keys do not use them yet).
      YAML::Emitter e;
      e << YAML::Flow << value;
      out[key] = {e.c_str(), line};
    }
  }
}

}  // namespace

Settings Settings::load(const std::filesystem::path& file) {
  const std::string text = strip_opencv_directive(read_file(file));
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ParseError(file, static_cast<size_t>(e.mark.line + 1), "invalid YAML: " + e.msg);
  }
  Settings s;
  s.source_ = file;
  if (root.IsNull()) return s;
  if (!root.IsMap()) throw ParseError(file, 1, "expected a map of 'Key: value' settings");
  std::map<std::string, std::pair<std::string, size_t>> flat;
  try {
    flatten(file, root, "", flat);
  } catch (const YAML::Exception& e) {
    throw ParseError(file, static_cast<size_t>(e.mark.line + 1), "invalid YAML: " + e.msg);
  }
  for (auto& [k, v] : flat) s.values_[k] = Entry{v.first, v.second};
  return s;
}

void Settings::set(const std::string& key, const std::string& value) { values_[key] = Entry{value, 0}; }

void Settings::fail_key(const std::string& key, const std::string& expected) const {
  const Entry& e = values_.at(key);
  const std::string what = fmt::format("{}: expected {}, got '{}'", key, expected, e.text);
  if (e.line > 0) throw ParseError(source_, e.line, what);
  throw Error(what);
}

std::optional<double> Settings::number(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  const std::string& t = it->second.text;
  double v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(v)) fail_key(key, "a number");
  return v;
}

std::optional<int> Settings::integer(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  const std::string& t = it->second.text;
  int v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || ptr != t.data() + t.size()) fail_key(key, "an integer");
  return v;
}

std::optional<std::string> Settings::string(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  return it->second.text;
}

std::optional<CameraParams> Settings::camera() const {
  if (!has("Camera.fx")) return std::nullopt;
  CameraParams c;
  for (const char* key : {"Camera.fy", "Camera.cx", "Camera.cy"}) {
    if (!has(key)) {
      throw Error(fmt::format("{}: Camera.fx is set but {} is missing", source_.string(), key));
    }
  }
  c.fx = *number("Camera.fx");
  c.fy = *number("Camera.fy");
  c.cx = *number("Camera.cx");
  c.cy = *number("Camera.cy");
  c.k1 = number_or("Camera.k1", 0);
  c.k2 = number_or("Camera.k2", 0);
  c.p1 = number_or("Camera.p1", 0);
  c.p2 = number_or("Camera.p2", 0);
  c.k3 = number_or("Camera.k3", 0);
  c.width = integer_or("Camera.width", 0);
  c.height = integer_or("Camera.height", 0);
  c.fps = number_or("Camera.fps", 0);
  c.rgb = integer_or("Camera.RGB", 1) != 0;
  if (c.fx <= 0) fail_key("Camera.fx", "a positive focal length in pixels");
  if (c.fy <= 0) fail_key("Camera.fy", "a positive focal length in pixels");
  if (c.width < 0) fail_key("Camera.width", "a non-negative width in pixels");
  if (c.height < 0) fail_key("Camera.height", "a non-negative height in pixels");
  if (c.fps < 0) fail_key("Camera.fps", "a non-negative frame rate");
  return c;
}

OrbParams Settings::orb() const {
  OrbParams o;
  o.n_features = integer_or("ORBextractor.nFeatures", o.n_features);
  o.scale_factor = number_or("ORBextractor.scaleFactor", o.scale_factor);
  o.n_levels = integer_or("ORBextractor.nLevels", o.n_levels);
  o.ini_th_fast = integer_or("ORBextractor.iniThFAST", o.ini_th_fast);
  o.min_th_fast = integer_or("ORBextractor.minThFAST", o.min_th_fast);
  if (o.n_features <= 0) fail_key("ORBextractor.nFeatures", "a positive feature count");
  if (o.scale_factor <= 1.0) fail_key("ORBextractor.scaleFactor", "a scale factor above 1");
  if (o.n_levels < 1 || o.n_levels > 32) fail_key("ORBextractor.nLevels", "a level count from 1 to 32");
  if (o.ini_th_fast < 1 || o.ini_th_fast > 255) fail_key("ORBextractor.iniThFAST", "a FAST threshold from 1 to 255");
  if (o.min_th_fast < 1 || o.min_th_fast > 255) fail_key("ORBextractor.minThFAST", "a FAST threshold from 1 to 255");
  return o;
}

std::string describe(const CameraParams& c) {
  return fmt::format("camera: fx {} fy {} cx {} cy {} | k1 {} k2 {} p1 {} p2 {} k3 {} | {}x{} @ {} fps", c.fx,
                     c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3, c.width, c.height, c.fps);
}

std::string describe(const OrbParams& o) {
  return fmt::format("ORB extractor: {} features, {} levels, scale {}, FAST {} / {}", o.n_features, o.n_levels,
                     o.scale_factor, o.ini_th_fast, o.min_th_fast);
}

}  // namespace darkslam::io
