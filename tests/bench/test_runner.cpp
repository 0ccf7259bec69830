// The benchmark runner with a stand-in for the darkslam executable (a shell script that behaves
// per enhancer: a good run, a crash, a hang, a failure), so that crash and timeout records,
// resume and interruption are tested in seconds, without SLAM.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bench/runner.h"
#include "common/error.h"
#include "eval/plot.h"
#include "io/text.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::bench;
namespace fs = std::filesystem;

namespace {

// A 12-frame TUM dataset (10 Hz, 64x48) with intrinsics and a circular ground truth.
fs::path write_dataset(const test::TempDir& dir) {
  const fs::path root = dir / "seq";
  fs::create_directories(root / "rgb");
  std::string rgb, gt, states;
  for (int i = 0; i < 12; ++i) {
    const double t = 100.0 + 0.1 * i;
    const std::string name = fmt::format("rgb/{:06d}.png", i);
    cv::Mat image(48, 64, CV_8UC1);
    cv::randu(image, 0, 255);
    cv::imwrite((root / name).string(), image);
    rgb += fmt::format("{:.6f} {}\n", t, name);
    const double a = 0.3 * i;
    gt += fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} 0 0 {:.9f} {:.9f}\n", t, std::cos(a), std::sin(a), 0.02 * i,
                      std::sin(a / 2), std::cos(a / 2));
    states += fmt::format("{:.6f} OK 0\n", t);
  }
  test::write_file(root / "rgb.txt", rgb);
  test::write_file(root / "groundtruth.txt", gt);
  test::write_file(root / "camera.yaml", "%YAML:1.0\nCamera.fx: 50.0\nCamera.fy: 50.0\nCamera.cx: 31.5\nCamera.cy: 23.5\n");
  // What the stand-in copies for a good run: the ground truth itself, every frame OK.
  test::write_file(dir / "good" / "trajectory.txt", gt);
  test::write_file(dir / "good" / "states.txt", states);
  test::write_file(dir / "good" / "summary.json",
                   "{\"frames\": 12, \"frames_tracked\": 12, \"tracked_fraction\": 1.0, \"maps\": 1,\n"
                   " \"timing_ms\": {\"enhance\": {\"median\": 0.5, \"count\": 12}, \"extract\": {\"median\": 4.0, "
                   "\"count\": 12},\n \"track\": {\"median\": 3.0, \"count\": 12}, \"total\": {\"median\": 7.5, "
                   "\"count\": 12}}}\n");
  return root;
}

// The stand-in executable: appends its arguments to `calls`, then by enhancer: none runs well,
// gamma:2 crashes (SIGSEGV), gamma:4 hangs, hist fails with exit 1. `matches` writes a result.
fs::path write_fake_darkslam(const test::TempDir& dir) {
  const fs::path script = dir / "fake-darkslam";
  test::write_file(script, fmt::format(R"(#!/bin/sh
echo "$@" >> '{calls}'
cmd=$1; shift
out=; json=; enh=
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift;;
    --json) json=$2; shift;;
    --enhancer) enh=$2; shift;;
  esac
  shift
done
if [ "$cmd" = matches ]; then
  printf '[{{"sequence": "seq", "enhancer": "%s", "extractor": "fake-orb", "step": 1, "pairs": 11, "mean_inliers": 42.5, "mean_matches": 50, "mean_keypoints": 100}}]\n' "$enh" > "$json"
  exit 0
fi
case "$enh" in
  none) cp '{good}/trajectory.txt' '{good}/states.txt' '{good}/summary.json' "$out/";;
  gamma:2) kill -SEGV $$;;
  gamma:4) sleep 120;;
  hist) echo "error: a failure" >&2; exit 1;;
esac
)",
                                       fmt::arg("calls", (dir / "calls").string()),
                                       fmt::arg("good", (dir / "good").string())));
  ::chmod(script.c_str(), 0755);
  return script;
}

size_t calls(const test::TempDir& dir) {
  if (!fs::exists(dir / "calls")) return 0;
  const std::string text = io::read_file(dir / "calls");
  return static_cast<size_t>(std::count(text.begin(), text.end(), '\n'));
}

Suite suite_for(const fs::path& dataset, std::vector<std::string> enhancers, size_t runs) {
  Suite s;
  s.name = "fake";
  Sequence q;
  q.name = q.group = q.level = "seq";
  q.dataset = dataset.string();
  s.sequences = {q};
  s.enhancers = std::move(enhancers);
  s.runs = runs;
  s.matching.enabled = false;
  return s;
}

BenchOptions options_for(const test::TempDir& dir, const fs::path& exe) {
  BenchOptions o;
  o.out_dir = dir / "out";
  o.executable = exe;
  o.jobs = 2;
  o.plots = false;
  o.progress = false;
  o.command_line = "test";
  return o;
}

nlohmann::json result_of(const test::TempDir& dir, const std::string& enh_slug, int run) {
  return nlohmann::json::parse(io::read_file(dir / "out" / "runs" / "seq" / enh_slug / fmt::format("run_{}", run) / "result.json"));
}

}  // namespace

TEST(BenchRunner, RecordsCrashesTimeoutsAndFailuresAsRows) {
  test::TempDir dir;
  const fs::path dataset = write_dataset(dir);
  Suite suite = suite_for(dataset, {"none", "gamma:2", "gamma:4", "hist"}, 1);
  suite.matching.enabled = true;
  BenchOptions o = options_for(dir, write_fake_darkslam(dir));
  o.timeout_s = 1.0;
  o.plots = true;
  const BenchSummary s = run_bench(suite, o);
  EXPECT_FALSE(s.interrupted);
  EXPECT_EQ(s.planned_runs, 4u);
  EXPECT_EQ(s.finished_runs, 4u);
  EXPECT_EQ(s.finished_matches, 4u);
  EXPECT_EQ(s.ok, 1u);
  EXPECT_EQ(s.crashed, 1u);
  EXPECT_EQ(s.timeout, 1u);
  EXPECT_EQ(s.failed, 1u);

  const auto good = result_of(dir, "none", 1);
  EXPECT_EQ(good.at("status"), "ok");
  EXPECT_NEAR(good.at("cr").get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(good.at("ate_rmse_m").get<double>(), 0.0, 1e-6);
  EXPECT_DOUBLE_EQ(good.at("tracked_fraction").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(good.at("init_time_s").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(good.at("ms_per_frame").at("total").get<double>(), 7.5);
  const auto crash = result_of(dir, "gamma_2", 1);
  EXPECT_EQ(crash.at("status"), "crashed");
  EXPECT_EQ(crash.at("signal").get<int>(), 11);
  EXPECT_TRUE(crash.at("cr").is_null());
  const auto hang = result_of(dir, "gamma_4", 1);
  EXPECT_EQ(hang.at("status"), "timeout");
  EXPECT_GE(hang.at("wall_s").get<double>(), 1.0);
  const auto fail = result_of(dir, "hist", 1);
  EXPECT_EQ(fail.at("status"), "failed");
  EXPECT_EQ(fail.at("exit_code").get<int>(), 1);
  EXPECT_NE(io::read_file(dir / "out" / "runs" / "seq" / "hist" / "run_1" / "run.log").find("error: a failure"),
            std::string::npos);

  const auto results = nlohmann::json::parse(io::read_file(dir / "out" / "results.json"));
  EXPECT_EQ(results.at("runs").size(), 4u);
  EXPECT_EQ(results.at("matching").size(), 4u);
  EXPECT_DOUBLE_EQ(results.at("matching")[0].at("mean_inliers").get<double>(), 42.5);
  const std::string csv = io::read_file(dir / "out" / "results.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  for (const char* status : {",ok,", ",crashed,", ",timeout,", ",failed,"}) EXPECT_NE(csv.find(status), std::string::npos) << status;
  const std::string md = io::read_file(dir / "out" / "report.md");
  EXPECT_NE(md.find("| seq | 42.5 | 42.5 | 42.5 | 42.5 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| seq | 1.00 | 0.00 †1 | 0.00 †1 | 0.00 †1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("## Runs that did not finish cleanly"), std::string::npos) << md;
  if (eval::gnuplot_available()) {
    EXPECT_TRUE(fs::exists(dir / "out" / "plots" / "cr_seq.png"));
    EXPECT_TRUE(fs::exists(dir / "out" / "plots" / "trajectories" / "seq" / "none.png"));
  }
}

TEST(BenchRunner, ResumeSkipsFinishedRuns) {
  test::TempDir dir;
  const fs::path dataset = write_dataset(dir);
  const Suite suite = suite_for(dataset, {"none", "gamma:2"}, 2);
  const BenchOptions o = options_for(dir, write_fake_darkslam(dir));
  BenchSummary s = run_bench(suite, o);
  EXPECT_EQ(s.finished_runs, 4u);
  EXPECT_EQ(calls(dir), 4u);

  s = run_bench(suite, o);  // everything recorded, crashes included: nothing runs
  EXPECT_EQ(s.skipped_runs, 4u);
  EXPECT_EQ(s.finished_runs, 0u);
  EXPECT_EQ(s.crashed, 2u);
  EXPECT_EQ(calls(dir), 4u);
  EXPECT_EQ(nlohmann::json::parse(io::read_file(dir / "out" / "results.json")).at("runs").size(), 4u);

  BenchOptions retry = o;
  retry.retry_failed = true;  // the two crashes run again
  s = run_bench(suite, retry);
  EXPECT_EQ(s.skipped_runs, 2u);
  EXPECT_EQ(s.finished_runs, 2u);
  EXPECT_EQ(calls(dir), 6u);

  Suite changed = suite;
  changed.max_frames = 5;  // another command: the old results are stale
  s = run_bench(changed, o);
  EXPECT_EQ(s.skipped_runs, 0u);
  EXPECT_EQ(s.finished_runs, 4u);
  EXPECT_EQ(calls(dir), 10u);
  EXPECT_EQ(result_of(dir, "none", 1).at("frames").get<int>(), 12);
}

TEST(BenchRunner, InterruptionKeepsWhatFinishedAndResumesTheRest) {
  test::TempDir dir;
  const fs::path dataset = write_dataset(dir);
  const Suite suite = suite_for(dataset, {"none", "gamma:4"}, 1);
  BenchOptions o = options_for(dir, write_fake_darkslam(dir));
  o.timeout_s = 100.0;
  // Ctrl-C as soon as the good run is recorded, while the hanging one still runs.
  const fs::path done = dir / "out" / "runs" / "seq" / "none" / "run_1" / "result.json";
  o.should_stop = [&] { return fs::exists(done); };
  BenchSummary s = run_bench(suite, o);
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(s.finished_runs, 1u);
  EXPECT_FALSE(fs::exists(dir / "out" / "runs" / "seq" / "gamma_4" / "run_1" / "result.json"));
  const auto results = nlohmann::json::parse(io::read_file(dir / "out" / "results.json"));
  EXPECT_TRUE(results.at("interrupted").get<bool>());
  ASSERT_EQ(results.at("runs").size(), 1u);
  EXPECT_EQ(results.at("runs")[0].at("enhancer"), "none");
  EXPECT_NE(io::read_file(dir / "out" / "report.md").find("interrupted"), std::string::npos);

  o.should_stop = {};
  o.timeout_s = 0.5;
  s = run_bench(suite, o);  // the interrupted run runs again (and times out); the good one is kept
  EXPECT_FALSE(s.interrupted);
  EXPECT_EQ(s.skipped_runs, 1u);
  EXPECT_EQ(s.finished_runs, 1u);
  EXPECT_EQ(s.timeout, 1u);
  EXPECT_EQ(calls(dir), 3u);
}

TEST(BenchRunner, FewerThanThreePosesIsCrZeroWithoutAte) {
  test::TempDir dir;
  const fs::path dataset = write_dataset(dir);
  // Keep two poses of the good trajectory.
  const std::string gt = io::read_file(dir / "good" / "trajectory.txt");
  const auto second = gt.find('\n', gt.find('\n') + 1);
  test::write_file(dir / "good" / "trajectory.txt", gt.substr(0, second + 1));
  const BenchSummary s = run_bench(suite_for(dataset, {"none"}, 1), options_for(dir, write_fake_darkslam(dir)));
  EXPECT_EQ(s.ok, 1u);
  const auto r = result_of(dir, "none", 1);
  EXPECT_EQ(r.at("status"), "ok");
  EXPECT_EQ(r.at("est_poses").get<int>(), 2);
  EXPECT_DOUBLE_EQ(r.at("cr").get<double>(), 0.0);
  EXPECT_TRUE(r.at("ate_rmse_m").is_null());
  EXPECT_NE(r.at("note").get<std::string>().find("2 poses"), std::string::npos);
}

TEST(BenchRunner, ABadEnhancerStopsBeforeAnyRun) {
  test::TempDir dir;
  const fs::path dataset = write_dataset(dir);
  EXPECT_THROW(run_bench(suite_for(dataset, {"none", "no-such-method"}, 1), options_for(dir, write_fake_darkslam(dir))),
               Error);
  EXPECT_EQ(calls(dir), 0u);
}
