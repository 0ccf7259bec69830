// A table of settings keys for an options struct T: one row per key with the field it sets,
// what it accepts, a one-line doc and how to read and show it. Loading, validation, the
// start-up echo and the README's table are all produced from the same rows, so a key cannot
// be read without being documented and logged, or logged with a value that is not the one used.
//
//   io::OptionTable<Opts> t;
//   t.push_back(io::integer_option<Opts>("Foo.count", DARKSLAM_FIELD(count), 1, 100, "what it counts"));
//   io::read_options(t, settings, opts);   // absent keys keep opts' values
#pragma once

#include <fmt/format.h>

#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "io/settings.h"

namespace darkslam::io {

template <class T>
struct OptionRow {
  std::string key;      // settings key, e.g. "DarkSLAM.tracking.minInliers"
  std::string field;    // the member it sets, e.g. "min_inliers_tracking"
  std::string accepts;  // what the validator takes, e.g. "an integer in [1, 1000]"
  std::string doc;      // one line for the README table
  // Reads the key when present (type and range checked; errors name file, line and key).
  std::function<void(const Settings&, T&)> read;
  // The value as a settings file would write it.
  std::function<std::string(const T&)> show;
};

template <class T>
using OptionTable = std::vector<OptionRow<T>>;

// A member and its name in one go: DARKSLAM_FIELD(two_view.min_parallax_deg).
#define DARKSLAM_FIELD(path) #path, [](auto& o) -> auto& { return o.path; }

// A closed or half-open interval of accepted numbers, with its text for messages and docs.
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const;
};
inline Interval at_least(double lo) { return {lo}; }
inline Interval above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, false}; }
inline Interval within(double lo, double hi) { return {lo, hi}; }

template <class T, class Get>
OptionRow<T> integer_option(std::string key, std::string field, Get get, int lo, int hi, std::string doc) {
  const std::string accepts = hi == std::numeric_limits<int>::max() ? fmt::format("an integer >= {}", lo)
                                                                   : fmt::format("an integer in [{}, {}]", lo, hi);
  auto read = [key, get, lo, hi, accepts](const Settings& s, T& o) {
    const auto v = s.integer(key);
    if (!v) return;
    if (*v < lo || *v > hi) s.fail_value(key, accepts);
    get(o) = *v;
  };
  auto show = [get](const T& o) { return fmt::format("{}", get(o)); };
  return {std::move(key), std::move(field), accepts, std::move(doc), read, show};
}

template <class T, class Get>
OptionRow<T> number_option(std::string key, std::string field, Get get, Interval range, std::string doc) {
  const std::string accepts = "a number " + range.text();
  auto read = [key, get, range, accepts](const Settings& s, T& o) {
    const auto v = s.number(key);
    if (!v) return;
    if (!range.contains(*v)) s.fail_value(key, accepts);
    get(o) = *v;
  };
  auto show = [get](const T& o) { return fmt::format("{}", get(o)); };
  return {std::move(key), std::move(field), accepts, std::move(doc), read, show};
}

// 0 or 1 in the file, a bool in the struct.
template <class T, class Get>
OptionRow<T> flag_option(std::string key, std::string field, Get get, std::string doc) {
  auto read = [key, get](const Settings& s, T& o) {
    const auto v = s.integer(key);
    if (!v) return;
    if (*v != 0 && *v != 1) s.fail_value(key, "0 or 1");
    get(o) = *v == 1;
  };
  auto show = [get](const T& o) { return std::string(get(o) ? "1" : "0"); };
  return {std::move(key), std::move(field), "0 or 1", std::move(doc), read, show};
}

// One of a few names in the file, an enum (or any comparable value) in the struct.
template <class T, class Get, class E>
OptionRow<T> choice_option(std::string key, std::string field, Get get, std::vector<std::pair<std::string, E>> names,
                           std::string doc) {
  std::string accepts;
  for (size_t k = 0; k < names.size(); ++k) accepts += (k == 0 ? "" : k + 1 == names.size() ? " or " : ", ") + names[k].first;
  auto read = [key, get, names, accepts](const Settings& s, T& o) {
    const auto v = s.string(key);
    if (!v) return;
    for (const auto& [name, value] : names)
      if (*v == name) return void(get(o) = value);
    s.fail_value(key, accepts);
  };
  auto show = [get, names](const T& o) {
    for (const auto& [name, value] : names)
      if (get(o) == value) return name;
    return std::string("?");
  };
  return {std::move(key), std::move(field), accepts, std::move(doc), read, show};
}

template <class T, class Get>
OptionRow<T> text_option(std::string key, std::string field, Get get, std::string accepts, std::string doc) {
  auto read = [key, get](const Settings& s, T& o) {
    if (const auto v = s.string(key)) get(o) = *v;
  };
  auto show = [get](const T& o) {
    const std::string& v = get(o);
    return v.empty() ? std::string("\"\"") : v;
  };
  return {std::move(key), std::move(field), std::move(accepts), std::move(doc), read, show};
}

// The rows of a member struct (U inside T), keys unchanged, fields prefixed ("extractor.").
template <class T, class U, class Get>
void append_nested(OptionTable<T>& table, const OptionTable<U>& rows, const std::string& prefix, Get get) {
  for (const OptionRow<U>& r : rows) {
    auto read = [r, get](const Settings& s, T& o) { r.read(s, get(o)); };
    auto show = [r, get](const T& o) { return r.show(get(o)); };
    table.push_back({r.key, prefix + r.field, r.accepts, r.doc, read, show});
  }
}

template <class T>
void read_options(const OptionTable<T>& table, const Settings& settings, T& options) {
  for (const OptionRow<T>& r : table) r.read(settings, options);
}

// Start-up echo: the rows grouped by key prefix (the part before the last dot), one line per
// group: "DarkSLAM.tracking: minInliers 30, wideRadius 0, ...".
template <class T>
std::string describe_options(const OptionTable<T>& table, const T& options) {
  std::vector<std::pair<std::string, std::string>> groups;
  for (const OptionRow<T>& r : table) {
    const size_t dot = r.key.rfind('.');
    const std::string group = dot == std::string::npos ? std::string() : r.key.substr(0, dot);
    const std::string item = r.key.substr(dot == std::string::npos ? 0 : dot + 1) + " " + r.show(options);
    if (groups.empty() || groups.back().first != group) groups.emplace_back(group, item);
    else groups.back().second += ", " + item;
  }
  std::string out;
  for (const auto& [group, items] : groups) out += (out.empty() ? "" : "\n") + group + ": " + items;
  return out;
}

// The README table: key | default | accepts | meaning.
template <class T>
std::string markdown_options(const OptionTable<T>& table, const T& defaults) {
  std::string out = "| key | default | accepts | meaning |\n|---|---|---|---|\n";
  for (const OptionRow<T>& r : table)
    out += fmt::format("| `{}` | {} | {} | {} |\n", r.key, r.show(defaults), r.accepts, r.doc);
  return out;
}

}  // namespace darkslam::io
