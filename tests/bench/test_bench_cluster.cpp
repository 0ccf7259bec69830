// `darkslam bench plan | job | collect` end to end on the real executable: the same records
// through the local pool and through GNU parallel (Debian's `parallel`), a lost job found and
// rerun, and the bad inputs (an index out of range, a foreign folder, another version's plan, a
// moved folder). The Slurm path is scripts/test-slurm (it needs root to start the daemons).
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "io/text.h"
#include "support/test_support.h"

using namespace darkslam;
namespace fs = std::filesystem;

namespace {

std::string q(const fs::path& p) { return fmt::format("'{}'", p.string()); }
std::string bench_cmd(const std::string& args) { return q(test::darkslam_exe()) + " bench " + args; }

// Two enhancers (gamma:2 enhanced once, with --precompute-ms 0), two inline runs each and the
// matching experiment, on a short rendered room: a plan with every kind of job.
void write_suite(const fs::path& file) {
  test::write_file(file, "name: cluster-test\nenhancers: [none, gamma:2]\nruns: 2\nmatching: {step: 2}\n"
                         "run_args: [--no-mapping-thread]\nsequences:\n"
                         "  - {name: room, render: {preset: shaded, frames: 60, laps: 1, seed: 2}}\n");
}

// results.json's records without the times, the output folder's path replaced by OUT.
std::vector<nlohmann::json> records(const fs::path& out) {
  const auto j = nlohmann::json::parse(io::read_file(out / "results.json"));
  std::vector<nlohmann::json> list;
  for (const char* kind : {"runs", "matching"}) {
    for (auto r : j.at(kind)) {
      r.erase("wall_s");
      r.erase("ms_per_frame");
      // A run of a slow enhancer notes the enhance-once pass's time per frame: a time too.
      if (r.contains("note")) {
        r["note"] = std::regex_replace(r["note"].get<std::string>(), std::regex(R"(\([0-9.]+ ms per frame\))"), "(T)");
      }
      for (auto& arg : r.at("command")) {
        std::string a = arg.get<std::string>();
        const auto at = a.find(out.string());
        if (at != std::string::npos) a.replace(at, out.string().size(), "OUT");
        arg = a;
      }
      list.push_back(r);
    }
  }
  return list;
}

// The report's Correct Rate table (medians and ranges over the runs, no times).
std::string cr_table(const fs::path& out) {
  const std::string md = io::read_file(out / "report.md");
  const auto at = md.find("\n## Correct Rate");
  if (at == std::string::npos) return "";
  return md.substr(at, md.find("\n## ", at + 1) - at);
}

class BenchCluster : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    write_suite(dir() / "suite.yaml");
    const auto r = test::run_command(bench_cmd("plan --suite " + q(dir() / "suite.yaml") + " --out " + q(planned()) +
                                               " --precompute-ms 0"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path dir() { return dir_->path(); }
  static fs::path planned() { return dir() / "planned"; }
  static test::TempDir* dir_;
};
test::TempDir* BenchCluster::dir_ = nullptr;

// The issue's check: the smoke suite with inline mapping and seeds gives the same records, and
// the same report tables, through the local pool and through GNU parallel.
TEST_F(BenchCluster, GnuParallelGivesTheLocalPoolsRecordsAndReport) {
  if (test::run_command("command -v parallel").exit_code != 0) GTEST_SKIP() << "GNU parallel is not installed (scripts/install-deps)";
  const std::string suite = "--suite smoke --run-arg=--no-mapping-thread --precompute-ms 0";
  const fs::path local = dir() / "local", smoke = dir() / "smoke";
  auto r = test::run_command(bench_cmd(suite + " --out " + q(local) + " -q --no-plots"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(bench_cmd("plan " + suite + " --out " + q(smoke)));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const auto plan = nlohmann::json::parse(io::read_file(smoke / "plan.json"));
  ASSERT_EQ(plan.at("jobs").size(), 7u);  // 1 enhance-once (gamma:2), 4 runs, 2 matching experiments
  EXPECT_EQ(plan["jobs"][0].at("kind"), "enhance");
  EXPECT_FALSE(plan["jobs"][1].contains("enhance_job"));  // none reads the frames as they are
  EXPECT_EQ(plan["jobs"][2].at("enhance_job"), 0);
  r = test::run_command(q(smoke / "run-parallel.sh") + " -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("bench collect: 4 runs and 2 matching experiments recorded (0 not ok)"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(smoke / "parallel-jobs.joblog"));

  const auto a = records(local), b = records(smoke);
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]) << "record " << i;
    if (i < 4) EXPECT_GT(b[i].at("frames_tracked").get<int>(), 30) << b[i].dump();
  }
  const std::string table = cr_table(smoke);
  EXPECT_FALSE(table.empty());
  EXPECT_EQ(table, cr_table(local));

  // A second pass finds everything recorded: the joblog skips the jobs, collect agrees.
  r = test::run_command(q(smoke / "run-parallel.sh") + " -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(records(smoke), b);
}

TEST_F(BenchCluster, ALostJobIsNamedByCollectAndRunsAgain) {
  // Jobs one at a time, as a scheduler would run them.
  const auto plan = nlohmann::json::parse(io::read_file(planned() / "plan.json"));
  for (size_t i = 0; i < plan.at("jobs").size(); ++i) {
    const auto r = test::run_command(bench_cmd(fmt::format("job {} {}", q(planned()), i)));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  auto r = test::run_command(bench_cmd("job " + q(planned()) + " 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("recorded already"), std::string::npos) << r.output;

  // Job 3's record lost (a preempted task, a node that died before it wrote it).
  const fs::path folder = planned() / plan["jobs"][3].at("folder").get<std::string>();
  const std::string before = io::read_file(folder / "result.json");
  fs::remove(folder / "result.json");
  r = test::run_command(bench_cmd("collect --no-plots " + q(planned())));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("1 of 7 jobs have no record"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(fmt::format("3 ({})", plan["jobs"][3].at("folder").get<std::string>())), std::string::npos) << r.output;
  EXPECT_NE(io::read_file(planned() / "report.md").find("nterrupted"), std::string::npos);

  r = test::run_command(bench_cmd("job " + q(planned()) + " 3"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(bench_cmd("collect --no-plots " + q(planned())));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  auto strip = [](std::string s) {
    auto j = nlohmann::json::parse(s);
    j.erase("wall_s");
    j.erase("ms_per_frame");
    return j;
  };
  EXPECT_EQ(strip(io::read_file(folder / "result.json")), strip(before));
}

TEST_F(BenchCluster, BadInputIsAClearError) {
  auto r = test::run_command(bench_cmd("job " + q(planned()) + " 7"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("job 7 is out of range"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("jobs 0 to 6"), std::string::npos) << r.output;

  const fs::path foreign = dir() / "foreign";
  fs::create_directories(foreign);
  r = test::run_command(bench_cmd("collect " + q(foreign)));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no plan.json: not a folder written by `darkslam bench plan`"), std::string::npos) << r.output;
  test::write_file(foreign / "plan.json", "{\"something\": 1}\n");
  r = test::run_command(bench_cmd("job " + q(foreign) + " 0"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("not a plan written by `darkslam bench plan`"), std::string::npos) << r.output;

  // A plan of another version, and one truncated.
  const fs::path other = dir() / "other";
  fs::create_directories(other);
  auto plan = nlohmann::json::parse(io::read_file(planned() / "plan.json"));
  plan["darkslam_version"] = "0.0.9";
  plan["out_dir"] = other.string();
  test::write_file(other / "plan.json", plan.dump());
  r = test::run_command(bench_cmd("collect " + q(other)));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("was written by darkslam 0.0.9"), std::string::npos) << r.output;
  const std::string text = io::read_file(planned() / "plan.json");
  test::write_file(other / "plan.json", text.substr(0, text.size() / 2));
  r = test::run_command(bench_cmd("collect " + q(other)));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("plan.json: not valid JSON"), std::string::npos) << r.output;

  // The planned folder copied elsewhere: its commands name the old paths.
  test::write_file(other / "plan.json", text);
  r = test::run_command(bench_cmd("job " + q(other) + " 1"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("must be at the same path on every machine"), std::string::npos) << r.output;

  r = test::run_command(bench_cmd("job " + q(planned())));
  EXPECT_EQ(r.exit_code, 2) << r.output;  // N missing: a usage error
}

}  // namespace

namespace {

// A suite with a simulated sequence (the general suite's darkened real sequences): darkened once
// into OUT/data, its ground truth and camera carried over, scored; a second plan reuses it.
TEST(BenchSimulated, ASequenceDarkenedBySimulateIsMadeOnceAndScored) {
  if (test::shared_dir().empty()) GTEST_SKIP() << "../shared is absent (slider_depth)";
  test::TempDir dir;
  test::write_file(dir / "s.yaml",
                   fmt::format("enhancers: [auto]\nruns: 1\nmatching: false\nrun_args: [--no-mapping-thread]\n"
                               "sequences:\n  - name: slider_dark\n    scoring: {{rot_from: orientations}}\n"
                               "    simulate: {{dataset: {}, preset: dark}}\n",
                               (test::shared_dir() / "data" / "slider_depth").string()));
  const fs::path out = dir / "out";
  auto r = test::run_command(bench_cmd("plan --suite " + q(dir / "s.yaml") + " --out " + q(out)));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path data = out / "data" / "slider_dark";
  ASSERT_TRUE(fs::exists(data / "simulate.json"));
  EXPECT_TRUE(fs::exists(data / "camera.yaml"));
  EXPECT_TRUE(fs::exists(data / "groundtruth.txt"));
  const auto key = nlohmann::json::parse(io::read_file(data / "simulate.json"));
  EXPECT_EQ(key.at("preset"), "dark");
  r = test::run_command(bench_cmd("job " + q(out) + " 0"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(bench_cmd("collect --no-plots " + q(out)));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto results = nlohmann::json::parse(io::read_file(out / "results.json"));
  ASSERT_EQ(results.at("runs").size(), 1u);
  const auto& run = results["runs"][0];
  EXPECT_EQ(run.at("status"), "ok") << run.dump();
  EXPECT_TRUE(run.at("cr").is_number()) << run.dump();  // scored against the carried ground truth
  EXPECT_TRUE(run.at("failure").is_string());
  // Planning again finds the darkened copy made with the same options.
  r = test::run_command(bench_cmd("plan --suite " + q(dir / "s.yaml") + " --out " + q(out)));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("darkening"), std::string::npos) << r.output;
}

}  // namespace
