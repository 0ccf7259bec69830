#include "bench/suite.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <initializer_list>
#include <random>
#include <set>

#include "common/error.h"
#include "io/text.h"
#include "sim/camera_path.h"
#include "sim/render_dataset.h"
#include "sim/sensor_model.h"

namespace fs = std::filesystem;

namespace darkslam::bench {

const Sequence* Suite::find(const std::string& sequence_name) const {
  for (const auto& s : sequences)
    if (s.name == sequence_name) return &s;
  return nullptr;
}

void Suite::validate() const {
  if (sequences.empty()) fail("suite {}: no sequences", name);
  if (enhancers.empty()) fail("suite {}: no enhancers", name);
  if (runs == 0) fail("suite {}: runs must be at least 1", name);
  std::set<std::string> names, slugs;
  for (const auto& s : sequences) {
    if (s.name.empty()) fail("suite {}: a sequence without a name", name);
    if (!names.insert(s.name).second) fail("suite {}: two sequences are named {}", name, s.name);
    const int sources =
        !s.dataset.empty() + !s.dark_benchmark_level.empty() + s.render.has_value() + s.simulate.has_value();
    if (sources != 1) {
      fail("suite {}: sequence {} needs exactly one of dataset, dark_benchmark, render, simulate (has {})", name, s.name,
           sources);
    }
  }
  std::set<std::string> specs;
  for (const auto& e : enhancers) {
    if (!specs.insert(e).second) fail("suite {}: enhancer {} is listed twice", name, e);
    if (!slugs.insert(enhancer_slug(e)).second) fail("suite {}: two enhancers share the folder name {}", name, enhancer_slug(e));
  }
}

// "auto", the default front end, first: the report's headline row and column.
std::vector<std::string> paper_enhancers() {
  return {"auto", "none", "gamma:2", "gamma:4", "hist", "clahe", "zerodce", "zerodcepp", "sci:medium"};
}

Suite paper_suite(const fs::path& shared_dir) {
  Suite suite;
  suite.name = "paper";
  Scoring rpy;  // the SLAM issue's scoring of the rotation-dominant fr1_rpy
  rpy.rot_from = eval::RotationSource::Orientations;
  Sequence well_lit;
  well_lit.name = "fr1_rpy";
  well_lit.group = "fr1_rpy";
  well_lit.level = "well-lit";
  well_lit.dataset = (shared_dir / "data" / "tum_fr1_rpy").string();
  well_lit.scoring = rpy;
  suite.sequences.push_back(well_lit);
  for (const char* level : {"shaded", "semidark", "dark", "extreme"}) {
    Sequence s;
    s.name = std::string("fr1_rpy_") + level;
    s.group = "fr1_rpy";
    s.level = level;
    s.dark_benchmark_level = level;
    s.config = shared_dir / "data" / "tum_fr1_rpy" / "camera.yaml";
    s.scoring = rpy;
    suite.sequences.push_back(s);
  }
  for (const char* preset : {"shaded", "semidark", "dark"}) {
    Sequence s;
    s.name = std::string("room_") + preset;
    s.group = "room";
    s.level = preset;
    s.render = RenderSpec{};
    s.render->lux = sim::lux_preset(preset);
    suite.sequences.push_back(s);
  }
  suite.enhancers = paper_enhancers();
  suite.runs = 5;
  return suite;
}

Suite smoke_suite() {
  Suite suite;
  suite.name = "smoke";
  Sequence s;
  s.name = "room_smoke";
  s.group = "room";
  s.level = "shaded";
  s.render = RenderSpec{};
  s.render->lux = sim::lux_preset("shaded");
  s.render->frames = 160;
  s.render->laps = 1;
  s.render->fps = 20.0;
  suite.sequences.push_back(s);
  suite.enhancers = {"none", "gamma:2"};
  suite.runs = 2;
  suite.matching.step = 4;
  suite.matching.max_frames = 40;
  return suite;
}

nlohmann::json render_key(const RenderSpec& r) {
  return {{"scene", "room"}, {"trajectory", "rectangle"}, {"lux", r.lux},   {"frames", r.frames},
          {"fps", r.fps},    {"laps", r.laps},             {"seed", r.seed}, {"gaze", r.gaze}};
}

RenderSpec render_from_key(const nlohmann::json& key) {
  RenderSpec r;
  r.lux = key.at("lux").get<double>();
  r.frames = key.at("frames").get<int>();
  r.fps = key.at("fps").get<double>();
  r.laps = key.at("laps").get<int>();
  r.seed = key.at("seed").get<uint64_t>();
  r.gaze = key.at("gaze").get<std::string>();
  return r;
}

nlohmann::json simulate_key(const SimulateSpec& s) {
  return {{"dataset", s.dataset}, {"preset", s.preset}, {"seed", s.seed}};
}

SimulateSpec simulate_from_key(const nlohmann::json& key) {
  SimulateSpec s;
  s.dataset = key.at("dataset").get<std::string>();
  s.preset = key.at("preset").get<std::string>();
  s.seed = key.at("seed").get<uint64_t>();
  return s;
}

Suite general_suite(const fs::path& shared_dir, uint64_t draw_seed) {
  Suite suite;
  suite.name = "general";
  std::mt19937_64 rng(draw_seed);
  std::uniform_int_distribution<uint64_t> render_seed(kGeneralRenderSeeds.first, kGeneralRenderSeeds.second);
  std::vector<std::pair<std::string, double>> lights;
  for (const auto& p : sim::lux_presets()) lights.emplace_back(p.name, p.lux);
  lights.emplace_back("0.3lx", 0.3);
  for (const char* gaze : {"centre", "forward", "outward"}) {
    for (const auto& [level, lux] : lights) {
      Sequence s;
      s.name = fmt::format("room_{}_{}", gaze, level);
      s.group = fmt::format("room_{}", gaze);
      s.level = level;
      s.render = RenderSpec{};
      s.render->lux = lux;
      s.render->frames = 800;
      s.render->laps = 2;
      s.render->gaze = gaze;
      s.render->seed = render_seed(rng);
      suite.sequences.push_back(s);
    }
  }
  Scoring by_orientations;
  by_orientations.rot_from = eval::RotationSource::Orientations;
  for (const char* name : {"kitti_seq1", "slider_depth"}) {
    const std::string source = (shared_dir / "data" / name).string();
    Sequence lit;
    lit.name = lit.group = name;
    lit.level = "well-lit";
    lit.dataset = source;
    lit.scoring = by_orientations;
    suite.sequences.push_back(lit);
    for (const char* preset : {"shaded", "semidark", "dark", "extreme"}) {
      Sequence s;
      s.name = fmt::format("{}_{}", name, preset);
      s.group = name;
      s.level = preset;
      s.simulate = SimulateSpec{source, preset, 1};
      s.scoring = by_orientations;
      suite.sequences.push_back(s);
    }
  }
  for (const auto& s : paper_suite(shared_dir).sequences)
    if (s.group == "fr1_rpy") suite.sequences.push_back(s);
  suite.enhancers = {"auto", "none", "sci:medium", "learned:darkslam_gan"};
  suite.runs = 5;
  suite.matching.enabled = false;
  return suite;
}

// ---- suite files ------------------------------------------------------------------------

namespace {

// "tum:PATH" -> {"tum:", "PATH"}; a spec without a known prefix is all path.
std::pair<std::string, std::string> split_dataset_spec(const std::string& spec) {
  for (const char* prefix : {"tum:", "euroc:", "kitti:", "folder:", "video:"}) {
    if (spec.rfind(prefix, 0) == 0) return {prefix, spec.substr(std::string(prefix).size())};
  }
  return {"", spec};
}

class SuiteReader {
 public:
  explicit SuiteReader(fs::path file) : file_(std::move(file)) {}

  [[noreturn]] void fail_at(const YAML::Node& node, const std::string& what) const {
    const auto mark = node.Mark();
    throw ParseError(file_, mark.line >= 0 ? static_cast<size_t>(mark.line) + 1 : 0, what);
  }

  // Every key of `map` must be one of `allowed`.
  void check_keys(const YAML::Node& map, std::initializer_list<const char*> allowed, const std::string& what) const {
    if (!map.IsMap()) fail_at(map, fmt::format("{} must be a mapping (key: value)", what));
    for (const auto& kv : map) {
      const std::string key = kv.first.Scalar();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail_at(kv.first, fmt::format("unknown key '{}' in {} (expected one of: {})", key, what, list));
      }
    }
  }

  std::string text(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail_at(n, fmt::format("{} must be a string", what));
    return n.Scalar();
  }
  double number(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail_at(n, fmt::format("{} must be a number", what));
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      fail_at(n, fmt::format("{} must be a number, not '{}'", what, n.Scalar()));
    }
  }
  double positive(const YAML::Node& n, const std::string& what) const {
    const double v = number(n, what);
    if (!(v > 0)) fail_at(n, fmt::format("{} must be positive, not {}", what, n.Scalar()));
    return v;
  }
  int64_t integer(const YAML::Node& n, const std::string& what, int64_t min_value) const {
    if (!n.IsScalar()) fail_at(n, fmt::format("{} must be an integer", what));
    int64_t v = 0;
    try {
      v = n.as<int64_t>();
    } catch (const YAML::Exception&) {
      fail_at(n, fmt::format("{} must be an integer, not '{}'", what, n.Scalar()));
    }
    if (v < min_value) fail_at(n, fmt::format("{} must be at least {}, not {}", what, min_value, v));
    return v;
  }
  bool boolean(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail_at(n, fmt::format("{} must be true or false", what));
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail_at(n, fmt::format("{} must be true or false, not '{}'", what, n.Scalar()));
    }
  }
  std::vector<std::string> strings(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence()) fail_at(n, fmt::format("{} must be a list", what));
    std::vector<std::string> out;
    for (const auto& item : n) out.push_back(text(item, what + " entry"));
    return out;
  }
  fs::path path(const YAML::Node& n, const std::string& what) const {
    const fs::path p = text(n, what);
    return p.is_relative() ? (file_.parent_path() / p).lexically_normal() : p;
  }

  void scoring(const YAML::Node& n, Scoring& s) const {
    check_keys(n, {"rot_from", "ate_threshold", "aoe_threshold", "max_pose_interval", "crop_to_frames"}, "scoring");
    if (n["rot_from"]) {
      const std::string v = text(n["rot_from"], "rot_from");
      if (v != "positions" && v != "orientations") fail_at(n["rot_from"], "rot_from must be positions or orientations, not '" + v + "'");
      s.rot_from = eval::parse_rotation_source(v);
    }
    if (n["ate_threshold"]) s.ate_threshold_m = positive(n["ate_threshold"], "ate_threshold");
    if (n["aoe_threshold"]) s.aoe_threshold_deg = positive(n["aoe_threshold"], "aoe_threshold");
    if (n["max_pose_interval"]) s.max_pose_interval_s = positive(n["max_pose_interval"], "max_pose_interval");
    if (n["crop_to_frames"]) s.crop_to_frames = boolean(n["crop_to_frames"], "crop_to_frames");
  }

  RenderSpec render(const YAML::Node& n) const {
    check_keys(n, {"preset", "lux", "frames", "fps", "laps", "seed", "gaze"}, "render");
    RenderSpec r;
    if (n["preset"] && n["lux"]) fail_at(n, "render: give preset or lux, not both");
    if (!n["preset"] && !n["lux"]) fail_at(n, "render needs preset (bright, shaded, semidark, dark) or lux");
    if (n["preset"]) {
      const std::string preset = text(n["preset"], "render preset");
      try {
        r.lux = sim::lux_preset(preset);
      } catch (const Error& e) {
        fail_at(n["preset"], e.what());
      }
    }
    if (n["lux"]) r.lux = positive(n["lux"], "render lux");
    if (n["frames"]) r.frames = static_cast<int>(integer(n["frames"], "render frames", 2));
    if (n["fps"]) r.fps = positive(n["fps"], "render fps");
    if (n["laps"]) r.laps = static_cast<int>(integer(n["laps"], "render laps", 1));
    if (n["seed"]) r.seed = static_cast<uint64_t>(integer(n["seed"], "render seed", 0));
    if (n["gaze"]) {
      r.gaze = text(n["gaze"], "render gaze");
      try {
        sim::parse_gaze(r.gaze);
      } catch (const Error& e) {
        fail_at(n["gaze"], e.what());
      }
    }
    return r;
  }

  SimulateSpec simulate(const YAML::Node& n) const {
    check_keys(n, {"dataset", "preset", "seed"}, "simulate");
    SimulateSpec r;
    if (!n["dataset"] || !n["preset"]) fail_at(n, "simulate needs dataset (the well-lit source) and preset");
    const auto [prefix, spec_path] = split_dataset_spec(text(n["dataset"], "simulate dataset"));
    const fs::path p(spec_path);
    r.dataset = prefix + (p.is_relative() ? (file_.parent_path() / p).lexically_normal() : p).string();
    r.preset = text(n["preset"], "simulate preset");
    try {
      sim::sensor_preset(r.preset);
    } catch (const Error& e) {
      fail_at(n["preset"], e.what());
    }
    if (n["seed"]) r.seed = static_cast<uint64_t>(integer(n["seed"], "simulate seed", 0));
    return r;
  }

  Sequence sequence(const YAML::Node& n, const Scoring& defaults) const {
    check_keys(n,
               {"name", "dataset", "dark_benchmark", "render", "simulate", "config", "group", "level", "max_frames",
                "scoring"},
               "sequence");
    Sequence s;
    s.scoring = defaults;
    if (!n["name"]) fail_at(n, "sequence without a name");
    s.name = text(n["name"], "sequence name");
    if (s.name.empty() || s.name.find_first_of("/\\") != std::string::npos || s.name == "." || s.name == "..") {
      fail_at(n["name"], fmt::format("sequence name '{}' must be a plain folder name", s.name));
    }
    const int sources = static_cast<bool>(n["dataset"]) + static_cast<bool>(n["dark_benchmark"]) +
                        static_cast<bool>(n["render"]) + static_cast<bool>(n["simulate"]);
    if (sources != 1) {
      fail_at(n, fmt::format("sequence {} needs exactly one of dataset, dark_benchmark, render, simulate", s.name));
    }
    if (n["dataset"]) {
      // A bare path is relative to the suite file; a prefixed spec (tum:PATH, ...) too.
      const auto [prefix, spec_path] = split_dataset_spec(text(n["dataset"], "dataset"));
      const fs::path p(spec_path);
      s.dataset = prefix + (p.is_relative() ? (file_.parent_path() / p).lexically_normal() : p).string();
    }
    if (n["dark_benchmark"]) {
      s.dark_benchmark_level = text(n["dark_benchmark"], "dark_benchmark");
      const auto& l = s.dark_benchmark_level;
      if (l != "shaded" && l != "semidark" && l != "dark" && l != "extreme") {
        fail_at(n["dark_benchmark"], "dark_benchmark must be shaded, semidark, dark or extreme, not '" + l + "'");
      }
    }
    if (n["render"]) s.render = render(n["render"]);
    if (n["simulate"]) s.simulate = simulate(n["simulate"]);
    if (n["config"]) s.config = path(n["config"], "config");
    s.group = n["group"] ? text(n["group"], "group") : s.name;
    s.level = n["level"] ? text(n["level"], "level") : s.name;
    if (n["max_frames"]) s.max_frames = static_cast<size_t>(integer(n["max_frames"], "max_frames", 0));
    if (n["scoring"]) scoring(n["scoring"], s.scoring);
    return s;
  }

  Suite suite(const YAML::Node& root) const {
    check_keys(root, {"name", "sequences", "enhancers", "runs", "max_frames", "matching", "timeout_s", "run_args", "scoring"},
               "the suite");
    Suite s;
    s.name = root["name"] ? text(root["name"], "name") : file_.stem().string();
    if (root["runs"]) s.runs = static_cast<size_t>(integer(root["runs"], "runs", 1));
    if (root["max_frames"]) s.max_frames = static_cast<size_t>(integer(root["max_frames"], "max_frames", 0));
    if (root["timeout_s"]) s.timeout_s = number(root["timeout_s"], "timeout_s");
    if (s.timeout_s < 0) fail_at(root["timeout_s"], "timeout_s must be 0 (automatic) or positive");
    if (root["run_args"]) s.run_args = strings(root["run_args"], "run_args");
    if (!root["enhancers"]) fail_at(root, "the suite needs enhancers: [...]");
    s.enhancers = strings(root["enhancers"], "enhancers");
    if (s.enhancers.empty()) fail_at(root["enhancers"], "enhancers is empty");
    if (const YAML::Node m = root["matching"]) {
      if (m.IsScalar()) {
        s.matching.enabled = boolean(m, "matching");
      } else {
        check_keys(m, {"enabled", "step", "max_frames"}, "matching");
        if (m["enabled"]) s.matching.enabled = boolean(m["enabled"], "matching enabled");
        if (m["step"]) s.matching.step = static_cast<size_t>(integer(m["step"], "matching step", 1));
        if (m["max_frames"]) s.matching.max_frames = static_cast<size_t>(integer(m["max_frames"], "matching max_frames", 0));
      }
    }
    Scoring defaults;
    if (root["scoring"]) scoring(root["scoring"], defaults);
    if (!root["sequences"]) fail_at(root, "the suite needs sequences: [...]");
    const YAML::Node seqs = root["sequences"];
    if (!seqs.IsSequence() || seqs.size() == 0) fail_at(seqs, "sequences must be a non-empty list");
    std::set<std::string> names;
    for (const auto& n : seqs) {
      s.sequences.push_back(sequence(n, defaults));
      if (!names.insert(s.sequences.back().name).second) {
        fail_at(n["name"], fmt::format("a second sequence named {}", s.sequences.back().name));
      }
    }
    std::set<std::string> specs;
    size_t i = 0;
    for (const auto& e : root["enhancers"]) {
      if (!specs.insert(s.enhancers[i++]).second) fail_at(e, fmt::format("enhancer {} is listed twice", e.Scalar()));
    }
    return s;
  }

 private:
  fs::path file_;
};

}  // namespace

Suite load_suite_file(const fs::path& file) {
  const std::string content = io::read_file(file);
  YAML::Node root;
  try {
    root = YAML::Load(content);
  } catch (const YAML::ParserException& e) {
    throw ParseError(file, static_cast<size_t>(e.mark.line) + 1, e.msg);
  }
  if (!root.IsMap()) throw ParseError(file, 1, "a suite file is a mapping with sequences, enhancers, runs, ...");
  Suite suite = SuiteReader(file).suite(root);
  suite.validate();
  return suite;
}

Suite load_suite(const std::string& name_or_file, const fs::path& shared_dir, uint64_t draw_seed) {
  if (name_or_file == "paper") return paper_suite(shared_dir);
  if (name_or_file == "smoke") return smoke_suite();
  if (name_or_file == "general") return general_suite(shared_dir, draw_seed);
  if (!fs::is_regular_file(name_or_file)) {
    fail("--suite {}: neither a built-in suite (paper, smoke, general) nor a suite file", name_or_file);
  }
  return load_suite_file(name_or_file);
}

void apply_overrides(Suite& suite, const SuiteOverrides& o) {
  if (!o.datasets.empty()) {
    std::vector<Sequence> selected, added;
    for (const auto& value : o.datasets) {
      if (const Sequence* s = suite.find(value)) {
        if (std::none_of(selected.begin(), selected.end(), [&](const Sequence& x) { return x.name == value; }))
          selected.push_back(*s);
        continue;
      }
      Sequence s;
      const std::string path = split_dataset_spec(value).second;
      std::string base = fs::path(path).lexically_normal().filename().string();
      if (base.empty() || base == "." || base == "..") base = fs::path(path).lexically_normal().parent_path().filename().string();
      if (base.empty()) base = "dataset";
      std::string name = base;
      for (int k = 2; suite.find(name) || std::any_of(added.begin(), added.end(), [&](const Sequence& x) { return x.name == name; }); ++k)
        name = fmt::format("{}_{}", base, k);
      s.name = s.group = s.level = name;
      s.dataset = value;
      s.config = o.config;
      s.scoring = o.scoring;
      added.push_back(s);
    }
    if (!selected.empty()) suite.sequences = selected;
    suite.sequences.insert(suite.sequences.end(), added.begin(), added.end());
  }
  if (!o.enhancers.empty()) {
    std::vector<std::string> selected, added;
    for (const auto& value : o.enhancers) {
      const bool known = std::find(suite.enhancers.begin(), suite.enhancers.end(), value) != suite.enhancers.end();
      auto& list = known ? selected : added;
      if (std::find(list.begin(), list.end(), value) == list.end()) list.push_back(value);
    }
    if (!selected.empty()) suite.enhancers = selected;
    suite.enhancers.insert(suite.enhancers.end(), added.begin(), added.end());
  }
  if (o.runs) suite.runs = *o.runs;
  if (o.max_frames) {
    suite.max_frames = *o.max_frames;
    for (auto& s : suite.sequences) s.max_frames = 0;
  }
  if (o.no_matching) suite.matching.enabled = false;
  suite.run_args.insert(suite.run_args.end(), o.run_args.begin(), o.run_args.end());
  suite.validate();
}

std::string enhancer_slug(const std::string& spec) {
  std::string slug;
  for (char c : spec) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                      c == '-' || c == '=' || c == '_';
    slug += keep ? c : '_';
  }
  if (slug.empty() || slug == "." || slug == "..") slug = "enhancer" + slug;
  if (slug.size() > 48) {
    uint64_t h = 1469598103934665603ULL;  // FNV-1a of the whole spec keeps shortened names apart
    for (unsigned char c : spec) h = (h ^ c) * 1099511628211ULL;
    slug = fmt::format("{}-{:08x}", slug.substr(0, 32), static_cast<uint32_t>(h ^ (h >> 32)));
  }
  return slug;
}

}  // namespace darkslam::bench
