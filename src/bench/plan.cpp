#include "bench/plan.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <ctime>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "enhance/enhancer.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/text.h"

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace darkslam::bench {

namespace {

constexpr int kPlanFormat = 1;

double job_timeout_s(const Suite& suite, const BenchOptions& o, const PreparedSequence& p) {
  if (o.timeout_s > 0) return o.timeout_s;
  if (suite.timeout_s > 0) return suite.timeout_s;
  return automatic_timeout_s(p.duration_s());
}

// Per (sequence, enhancer): the enhance-once job of a slow enhancer.
std::vector<std::vector<std::optional<size_t>>> plan_enhance_jobs(const Suite& suite, const BenchOptions& o,
                                                                  const std::vector<double>& ms, Plan& plan) {
  std::vector<std::vector<std::optional<size_t>>> job_of(plan.sequences.size(),
                                                         std::vector<std::optional<size_t>>(suite.enhancers.size()));
  if (o.precompute_ms < 0) return job_of;
  for (size_t e = 0; e < suite.enhancers.size(); ++e) {
    if (!(ms.at(e) > o.precompute_ms) || suite.enhancers[e] == "none") continue;
    spdlog::info("bench: {} takes {:.3g} ms per frame (> {:g}): each sequence is enhanced once for its runs",
                 suite.enhancers[e], ms[e], o.precompute_ms);
    plan.precomputed.push_back(fmt::format("{} ({:.3g} ms per frame)", suite.enhancers[e], ms[e]));
    for (size_t s = 0; s < plan.sequences.size(); ++s) {
      Job j;
      j.kind = JobKind::Enhance;
      j.sequence = s;
      j.enhancer = e;
      j.folder = fs::path("enhanced") / plan.sequences[s].sequence.name / enhancer_slug(suite.enhancers[e]);
      j.command = {"enhance", "--in", plan.sequences[s].dataset, "--enhancer", suite.enhancers[e], "--gray"};
      if (!o.models_dir.empty()) j.command.insert(j.command.end(), {"--models", o.models_dir.string()});
      j.timeout_s = job_timeout_s(suite, o, plan.sequences[s]);
      job_of[s][e] = plan.jobs.size();
      plan.jobs.push_back(std::move(j));
    }
  }
  return job_of;
}

// A run's or matching experiment's commands: on the sequence with the enhancer (direct), or, for
// a slow enhancer, on its enhance-once job's frames with none; and its time limit.
template <typename Command>
void set_commands(const Plan& plan, const BenchOptions& o, size_t e, std::optional<size_t> enhance_job,
                  const Command& command, Job& j) {
  const PreparedSequence& p = plan.sequences[j.sequence];
  j.direct_command = command(p.dataset, plan.suite.enhancers[e]);
  j.enhance_job = enhance_job;
  j.command = enhance_job ? command((o.out_dir / plan.jobs[*enhance_job].folder / "frames").string(), "none")
                          : j.direct_command;
  j.timeout_s = job_timeout_s(plan.suite, o, p);
}

Job run_job(const Plan& plan, const BenchOptions& o, size_t s, size_t e, size_t k, std::optional<size_t> enhance_job) {
  const Suite& suite = plan.suite;
  const PreparedSequence& p = plan.sequences[s];
  auto command = [&](const std::string& dataset, const std::string& enhancer) {
    std::vector<std::string> c = {"run", "--dataset", dataset};
    if (!p.config.empty()) c.insert(c.end(), {"--config", p.config.string()});
    c.insert(c.end(), {"--enhancer", enhancer, "--seed", std::to_string(k)});
    if (!o.models_dir.empty()) c.insert(c.end(), {"--models", o.models_dir.string()});
    if (p.max_frames) c.insert(c.end(), {"--max-frames", std::to_string(p.max_frames)});
    c.push_back("-q");
    c.insert(c.end(), suite.run_args.begin(), suite.run_args.end());
    return c;
  };
  Job j;
  j.kind = JobKind::Run;
  j.sequence = s;
  j.enhancer = e;
  j.run = k;
  j.folder = fs::path("runs") / p.sequence.name / enhancer_slug(suite.enhancers[e]) / fmt::format("run_{}", k);
  set_commands(plan, o, e, enhance_job, command, j);
  return j;
}

Job match_job(const Plan& plan, const BenchOptions& o, size_t s, size_t e, std::optional<size_t> enhance_job) {
  const Suite& suite = plan.suite;
  const PreparedSequence& p = plan.sequences[s];
  const size_t max_frames = suite.matching.max_frames ? suite.matching.max_frames : p.max_frames;
  auto command = [&](const std::string& dataset, const std::string& enhancer) {
    std::vector<std::string> c = {"matches", "--dataset", dataset, "--enhancer", enhancer,
                                  "--step", std::to_string(suite.matching.step), "--quiet"};
    if (max_frames) c.insert(c.end(), {"--max-frames", std::to_string(max_frames)});
    if (!o.models_dir.empty()) c.insert(c.end(), {"--models", o.models_dir.string()});
    return c;
  };
  Job j;
  j.kind = JobKind::Match;
  j.sequence = s;
  j.enhancer = e;
  j.folder = fs::path("matching") / p.sequence.name / enhancer_slug(suite.enhancers[e]);
  set_commands(plan, o, e, enhance_job, command, j);
  return j;
}

}  // namespace

const char* darkslam_version() { return "0.1.0"; }

std::string local_time_text() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M %Z", &tm);
  return buf;
}

std::string to_string(JobKind kind) {
  switch (kind) {
    case JobKind::Enhance: return "enhance";
    case JobKind::Run: return "run";
    case JobKind::Match: return "match";
  }
  return "?";
}

size_t Plan::first_non_enhance_job() const {
  size_t i = 0;
  while (i < jobs.size() && jobs[i].kind == JobKind::Enhance) ++i;
  return i;
}

Plan make_plan(const Suite& suite, const BenchOptions& o) {
  suite.validate();
  if (o.executable.empty() || !fs::exists(o.executable)) fail("bench: the darkslam executable {} is missing", o.executable.string());
  // Every enhancer is built once here so that a bad spec or missing weights stop the bench
  // before hours of runs, not in every child.
  enhance::EnhancerOptions enhancer_options;
  enhancer_options.models_dir = o.models_dir;
  std::vector<std::unique_ptr<enhance::Enhancer>> enhancers;  // also timed below
  for (const auto& spec : suite.enhancers) enhancers.push_back(enhance::make_enhancer(spec, enhancer_options));

  Plan plan;
  plan.suite = suite;
  plan.out_dir = o.out_dir;
  plan.models_dir = o.models_dir;
  plan.command_line = o.command_line;
  plan.created = local_time_text();
  io::ensure_directory(o.out_dir);
  DataOptions data_options;
  data_options.data_dir = o.out_dir / "data";
  data_options.shared_dir = o.shared_dir;
  data_options.dark_benchmark_dir = o.dark_benchmark_dir;
  data_options.progress = o.progress;
  data_options.should_stop = o.should_stop;
  plan.sequences = prepare_sequences(suite, data_options);
  if (o.should_stop && o.should_stop()) throw Interrupted("interrupted while preparing the data");

  std::vector<double> ms(suite.enhancers.size(), 0.0);
  if (o.precompute_ms >= 0 && !plan.sequences.empty()) {
    io::DatasetOptions first_options;
    first_options.color = io::ColorMode::AsIs;  // as darkslam run reads it
    auto first = io::open_dataset(plan.sequences.front().dataset, first_options)->next();
    if (!first) fail("bench: sequence {} has no frames", plan.sequences.front().sequence.name);
    ms = time_enhancers(enhancers, first->image);
  }
  const auto enhance_job = plan_enhance_jobs(suite, o, ms, plan);

  // The first round of runs, then the matching experiments, then the other rounds: a partial
  // bench has one run of every cell early.
  auto add_matches = [&] {
    if (!suite.matching.enabled) return;
    for (size_t s = 0; s < plan.sequences.size(); ++s)
      for (size_t e = 0; e < suite.enhancers.size(); ++e) plan.jobs.push_back(match_job(plan, o, s, e, enhance_job[s][e]));
  };
  for (size_t k = 1; k <= suite.runs; ++k) {
    for (size_t s = 0; s < plan.sequences.size(); ++s)
      for (size_t e = 0; e < suite.enhancers.size(); ++e) plan.jobs.push_back(run_job(plan, o, s, e, k, enhance_job[s][e]));
    if (k == 1) add_matches();
  }
  return plan;
}

// ---- plan.json ------------------------------------------------------------------------------

namespace {

Json scoring_json(const Scoring& s) {
  return {{"rot_from", eval::to_string(s.rot_from)},     {"ate_threshold_m", s.ate_threshold_m},
          {"aoe_threshold_deg", s.aoe_threshold_deg},     {"max_pose_interval_s", s.max_pose_interval_s},
          {"crop_to_frames", s.crop_to_frames}};
}

Scoring scoring_from(const nlohmann::json& j) {
  Scoring s;
  s.rot_from = eval::parse_rotation_source(j.at("rot_from").get<std::string>());
  s.ate_threshold_m = j.at("ate_threshold_m").get<double>();
  s.aoe_threshold_deg = j.at("aoe_threshold_deg").get<double>();
  s.max_pose_interval_s = j.at("max_pose_interval_s").get<double>();
  s.crop_to_frames = j.at("crop_to_frames").get<bool>();
  return s;
}

Json sequence_json(const PreparedSequence& p) {
  const Sequence& s = p.sequence;
  Json j = {{"name", s.name}, {"group", s.group}, {"level", s.level}, {"scoring", scoring_json(s.scoring)}};
  if (!s.dataset.empty()) j["source"] = {{"dataset", s.dataset}};
  if (!s.dark_benchmark_level.empty()) j["source"] = {{"dark_benchmark", s.dark_benchmark_level}};
  if (s.render) j["source"] = {{"render", render_key(*s.render)}};
  if (s.simulate) j["source"] = {{"simulate", simulate_key(*s.simulate)}};
  j["config"] = s.config.string();
  j["max_frames"] = s.max_frames;
  j["prepared"] = {{"dataset", p.dataset}, {"config", p.config.string()}, {"max_frames", p.max_frames}};
  return j;
}

PreparedSequence sequence_from(const nlohmann::json& j) {
  PreparedSequence p;
  Sequence& s = p.sequence;
  s.name = j.at("name").get<std::string>();
  s.group = j.at("group").get<std::string>();
  s.level = j.at("level").get<std::string>();
  s.scoring = scoring_from(j.at("scoring"));
  const auto& source = j.at("source");
  if (source.contains("dataset")) s.dataset = source["dataset"].get<std::string>();
  if (source.contains("dark_benchmark")) s.dark_benchmark_level = source["dark_benchmark"].get<std::string>();
  if (source.contains("render")) s.render = render_from_key(source["render"]);
  if (source.contains("simulate")) s.simulate = simulate_from_key(source["simulate"]);
  s.config = j.at("config").get<std::string>();
  s.max_frames = j.at("max_frames").get<size_t>();
  const auto& prepared = j.at("prepared");
  p.dataset = prepared.at("dataset").get<std::string>();
  p.config = prepared.at("config").get<std::string>();
  p.max_frames = prepared.at("max_frames").get<size_t>();
  return p;
}

Json suite_json(const Suite& s) {
  return {{"name", s.name},
          {"enhancers", s.enhancers},
          {"runs", s.runs},
          {"max_frames", s.max_frames},
          {"matching", {{"enabled", s.matching.enabled}, {"step", s.matching.step}, {"max_frames", s.matching.max_frames}}},
          {"timeout_s", s.timeout_s},
          {"run_args", s.run_args}};
}

Suite suite_from(const nlohmann::json& j) {
  Suite s;
  s.name = j.at("name").get<std::string>();
  s.enhancers = j.at("enhancers").get<std::vector<std::string>>();
  s.runs = j.at("runs").get<size_t>();
  s.max_frames = j.at("max_frames").get<size_t>();
  const auto& m = j.at("matching");
  s.matching.enabled = m.at("enabled").get<bool>();
  s.matching.step = m.at("step").get<size_t>();
  s.matching.max_frames = m.at("max_frames").get<size_t>();
  s.timeout_s = j.at("timeout_s").get<double>();
  s.run_args = j.at("run_args").get<std::vector<std::string>>();
  return s;
}

Json job_json(const Job& job) {
  Json j = {{"kind", to_string(job.kind)},       {"sequence", job.sequence}, {"enhancer", job.enhancer},
            {"run", job.run},                     {"folder", job.folder.string()}, {"command", job.command},
            {"timeout_s", job.timeout_s}};
  if (job.enhance_job) {
    j["enhance_job"] = *job.enhance_job;
    j["direct_command"] = job.direct_command;
  }
  return j;
}

Job job_from(const nlohmann::json& j, size_t sequences, size_t enhancers, size_t index) {
  Job job;
  const std::string kind = j.at("kind").get<std::string>();
  if (kind == "enhance") job.kind = JobKind::Enhance;
  else if (kind == "run") job.kind = JobKind::Run;
  else if (kind == "match") job.kind = JobKind::Match;
  else fail("job {}: unknown kind '{}'", index, kind);
  job.sequence = j.at("sequence").get<size_t>();
  job.enhancer = j.at("enhancer").get<size_t>();
  if (job.sequence >= sequences || job.enhancer >= enhancers) fail("job {}: sequence or enhancer out of range", index);
  job.run = j.at("run").get<size_t>();
  job.folder = j.at("folder").get<std::string>();
  if (job.folder.empty() || job.folder.is_absolute() || job.folder.lexically_normal().string().rfind("..", 0) == 0)
    fail("job {}: folder '{}' is not inside the output folder", index, job.folder.string());
  job.command = j.at("command").get<std::vector<std::string>>();
  job.timeout_s = j.at("timeout_s").get<double>();
  if (j.contains("enhance_job")) {
    job.enhance_job = j["enhance_job"].get<size_t>();
    if (*job.enhance_job >= index) fail("job {}: it depends on a later job", index);
    job.direct_command = j.at("direct_command").get<std::vector<std::string>>();
  }
  return job;
}

}  // namespace

void save_plan_json(const Plan& plan, const fs::path& executable) {
  Json j;
  j["format"] = "darkslam-bench-plan";
  j["format_version"] = kPlanFormat;
  j["darkslam_version"] = darkslam_version();
  j["created"] = plan.created;
  j["command_line"] = plan.command_line;
  j["executable"] = executable.string();
  j["out_dir"] = plan.out_dir.string();
  j["models_dir"] = plan.models_dir.string();
  j["precomputed"] = plan.precomputed;
  j["suite"] = suite_json(plan.suite);
  j["sequences"] = Json::array();
  for (const auto& p : plan.sequences) j["sequences"].push_back(sequence_json(p));
  j["jobs"] = Json::array();
  for (const auto& job : plan.jobs) j["jobs"].push_back(job_json(job));
  io::write_text_atomic(plan.out_dir / "plan.json", j.dump(2) + "\n");
}

Plan load_plan(const fs::path& dir) {
  const fs::path file = dir / "plan.json";
  if (!fs::is_regular_file(file)) {
    fail("{}: no plan.json: not a folder written by `darkslam bench plan`", dir.string());
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(io::read_file(file));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not valid JSON ({})", file.string(), e.what());
  }
  if (!j.is_object() || j.value("format", "") != "darkslam-bench-plan") {
    fail("{}: not a plan written by `darkslam bench plan` (no \"format\": \"darkslam-bench-plan\")", file.string());
  }
  const int format = j.value("format_version", 0);
  const std::string version = j.value("darkslam_version", "?");
  if (format != kPlanFormat || version != darkslam_version()) {
    fail("{} was written by darkslam {} (plan format {}); this is darkslam {} (format {}): plan again with this "
         "version",
         file.string(), version, format, darkslam_version(), kPlanFormat);
  }
  Plan plan;
  plan.planned_by_command = false;
  try {
    plan.created = j.at("created").get<std::string>();
    plan.command_line = j.at("command_line").get<std::string>();
    plan.out_dir = j.at("out_dir").get<std::string>();
    plan.models_dir = j.at("models_dir").get<std::string>();
    plan.precomputed = j.at("precomputed").get<std::vector<std::string>>();
    plan.suite = suite_from(j.at("suite"));
    for (const auto& s : j.at("sequences")) {
      plan.sequences.push_back(sequence_from(s));
      plan.suite.sequences.push_back(plan.sequences.back().sequence);
    }
    const auto& jobs = j.at("jobs");
    for (size_t i = 0; i < jobs.size(); ++i)
      plan.jobs.push_back(job_from(jobs[i], plan.sequences.size(), plan.suite.enhancers.size(), i));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: malformed plan ({})", file.string(), e.what());
  } catch (const Error& e) {
    fail("{}: malformed plan ({})", file.string(), e.what());
  }
  std::error_code ec;
  if (!fs::equivalent(plan.out_dir, dir, ec)) {
    fail("{} was planned in {}: its commands name paths under that folder, so it must be at the same path on every "
         "machine (a shared filesystem)",
         dir.string(), plan.out_dir.string());
  }
  for (auto& p : plan.sequences) open_prepared(p);
  return plan;
}

}  // namespace darkslam::bench
