#include "enhance/spec.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>

#include "common/error.h"

namespace darkslam::enhance {

namespace {

constexpr std::string_view kDenoiseMarker = "+denoise=";

std::vector<std::string> split(std::string_view text, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t pos = text.find(sep, start);
    out.emplace_back(text.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return out;
}

// Fills `part` from "ARG,ARG,..." (empty text: no arguments).
void parse_args(std::string_view args, const std::string& spec, SpecPart& part) {
  if (args.empty()) return;
  for (const std::string& arg : split(args, ',')) {
    if (arg.empty()) fail("enhancer spec '{}': empty parameter in '{}' (expected KEY=VALUE or VALUE)", spec, args);
    const size_t eq = arg.find('=');
    if (eq == std::string::npos) {
      part.positional.push_back(arg);
      continue;
    }
    std::string key = arg.substr(0, eq), value = arg.substr(eq + 1);
    if (key.empty() || value.empty()) {
      fail("enhancer spec '{}': malformed parameter '{}' of {} (expected KEY=VALUE)", spec, arg, part.name);
    }
    part.named.emplace_back(std::move(key), std::move(value));
  }
}

}  // namespace

ParsedSpec parse_spec(const std::string& spec) {
  ParsedSpec parsed;
  parsed.text = spec;
  if (spec.empty()) fail("empty enhancer spec (expected e.g. none, gamma:2, clahe, sci:medium; see --list)");

  // Cut the modifiers off first: only "+denoise=" starts one.
  std::vector<std::string_view> pieces;
  std::string_view rest(spec);
  size_t pos = rest.find(kDenoiseMarker);
  pieces.push_back(rest.substr(0, pos));
  while (pos != std::string_view::npos) {
    rest = rest.substr(pos + 1);  // "denoise=..."
    pos = rest.find(kDenoiseMarker);
    pieces.push_back(rest.substr(0, pos));
  }

  const std::string_view method = pieces[0];
  const size_t colon = method.find(':');
  parsed.method.name = std::string(method.substr(0, colon));
  if (parsed.method.name.empty()) fail("enhancer spec '{}': no method name before ':' or '+'", spec);
  if (colon != std::string_view::npos) {
    if (colon + 1 == method.size()) fail("enhancer spec '{}': nothing after ':' (expected parameters)", spec);
    parse_args(method.substr(colon + 1), spec, parsed.method);
  }

  for (size_t i = 1; i < pieces.size(); ++i) {
    std::string_view piece = pieces[i].substr(std::string_view("denoise=").size());
    const size_t comma = piece.find(',');
    SpecPart part;
    part.name = std::string(piece.substr(0, comma));
    if (part.name.empty()) fail("enhancer spec '{}': '+denoise=' without a denoiser name", spec);
    if (comma != std::string_view::npos) parse_args(piece.substr(comma + 1), spec, part);
    parsed.denoisers.push_back(std::move(part));
  }
  return parsed;
}

ParamReader::ParamReader(const SpecPart& part, std::string spec_text, std::vector<std::string> positional_keys)
    : name_(part.name), spec_(std::move(spec_text)) {
  if (part.positional.size() > positional_keys.size()) {
    if (positional_keys.empty()) {
      fail("enhancer spec '{}': {} takes no value without a key, got '{}' (expected KEY=VALUE)", spec_, name_,
           part.positional.front());
    }
    fail("enhancer spec '{}': {} takes at most {} value(s) without a key ({}), got {}", spec_, name_,
         positional_keys.size(), fmt::join(positional_keys, ", "), part.positional.size());
  }
  for (size_t i = 0; i < part.positional.size(); ++i) values_.emplace_back(positional_keys[i], part.positional[i]);
  for (const auto& kv : part.named) {
    const bool duplicate =
        std::any_of(values_.begin(), values_.end(), [&](const auto& existing) { return existing.first == kv.first; });
    if (duplicate) fail("enhancer spec '{}': parameter {} of {} given twice", spec_, kv.first, name_);
    values_.push_back(kv);
  }
  used_.assign(values_.size(), false);
}

const std::string* ParamReader::find(const std::string& key) {
  if (std::find(known_.begin(), known_.end(), key) == known_.end()) known_.push_back(key);
  for (size_t i = 0; i < values_.size(); ++i) {
    if (values_[i].first == key) {
      used_[i] = true;
      return &values_[i].second;
    }
  }
  return nullptr;
}

bool ParamReader::has(const std::string& key) const {
  return std::any_of(values_.begin(), values_.end(), [&](const auto& kv) { return kv.first == key; });
}

void ParamReader::fail_param(const std::string& key, const std::string& value, const std::string& expected) const {
  fail("enhancer spec '{}': parameter {} of {}: expected {}, got '{}'", spec_, key, name_, expected, value);
}

std::string ParamReader::text(const std::string& key, const std::string& fallback) {
  const std::string* v = find(key);
  return v ? *v : fallback;
}

std::string ParamReader::required_text(const std::string& key) {
  const std::string* v = find(key);
  if (!v) fail("enhancer spec '{}': {} needs parameter {} (e.g. {}:{}=...)", spec_, name_, key, name_, key);
  return *v;
}

double ParamReader::number(const std::string& key, double fallback, double min, double max) {
  const std::string* v = find(key);
  if (!v) return fallback;
  double value = 0.0;
  const char* begin = v->data();
  const char* end = begin + v->size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  const std::string range = fmt::format("a number in [{}, {}]", format_number(min), format_number(max));
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) fail_param(key, *v, range);
  if (value < min || value > max) fail_param(key, *v, range);
  return value;
}

int ParamReader::integer(const std::string& key, int fallback, int min, int max) {
  const std::string* v = find(key);
  if (!v) return fallback;
  int value = 0;
  const char* begin = v->data();
  const char* end = begin + v->size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  const std::string range = fmt::format("an integer in [{}, {}]", min, max);
  if (ec != std::errc() || ptr != end || value < min || value > max) fail_param(key, *v, range);
  return value;
}

std::string ParamReader::choice(const std::string& key, const std::string& fallback,
                                const std::vector<std::string>& choices) {
  const std::string* v = find(key);
  if (!v) return fallback;
  if (std::find(choices.begin(), choices.end(), *v) == choices.end()) {
    fail_param(key, *v, fmt::format("one of {}", fmt::join(choices, ", ")));
  }
  return *v;
}

void ParamReader::finish() const {
  for (size_t i = 0; i < values_.size(); ++i) {
    if (used_[i]) continue;
    if (known_.empty()) {
      fail("enhancer spec '{}': unknown parameter {} ({} takes no parameters)", spec_, values_[i].first, name_);
    }
    fail("enhancer spec '{}': unknown parameter {} of {} (expected {})", spec_, values_[i].first, name_,
         fmt::join(known_, ", "));
  }
}

std::string format_number(double value) { return fmt::format("{}", value); }

}  // namespace darkslam::enhance
