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

std::vector<std::string> Settings::keys() const {
  std::vector<std::string> out;
  out.reserve(values_.size());
  for (const auto& [key, entry] : values_) out.push_back(key);
  return out;
}

size_t Settings::line(const std::string& key) const {
  const auto it = values_.find(key);
  return it == values_.end() ? 0 : it->second.line;
}

void Settings::fail_value(const std::string& key, const std::string& expected) const {
  const Entry& e = values_.at(key);
  const std::string what = fmt::format("{}: expected {}, got '{}'", key, expected, e.text);
  if (e.line > 0) throw ParseError(source_, e.line, what);
  if (!source_.empty()) fail("{}: {}", source_.string(), what);
  throw Error(what);
}

std::optional<double> Settings::number(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  const std::string& t = it->second.text;
  double v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(v)) fail_value(key, "a number");
  return v;
}

std::optional<int> Settings::integer(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  const std::string& t = it->second.text;
  int v = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || ptr != t.data() + t.size()) fail_value(key, "an integer");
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
  if (c.fx <= 0) fail_value("Camera.fx", "a positive focal length in pixels");
  if (c.fy <= 0) fail_value("Camera.fy", "a positive focal length in pixels");
  if (c.width < 0) fail_value("Camera.width", "a non-negative width in pixels");
  if (c.height < 0) fail_value("Camera.height", "a non-negative height in pixels");
  if (c.fps < 0) fail_value("Camera.fps", "a non-negative frame rate");
  return c;
}

std::string describe(const CameraParams& c) {
  return fmt::format("camera: fx {} fy {} cx {} cy {} | k1 {} k2 {} p1 {} p2 {} k3 {} | {}x{} @ {} fps", c.fx,
                     c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3, c.width, c.height, c.fps);
}

}  // namespace darkslam::io
