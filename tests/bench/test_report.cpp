// Aggregation and the report on hand-made records: medians and min-max, failed runs counted,
// the median run, Table I, CSV and JSON.
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "bench/records.h"
#include "bench/report.h"
#include "bench/score.h"
#include "common/error.h"
#include "io/atomic_file.h"

using namespace darkslam;
using namespace darkslam::bench;

namespace {

RunRecord ok_run(const std::string& seq, const std::string& enh, size_t run, double cr, std::optional<double> ate) {
  RunRecord r;
  r.sequence = seq;
  r.group = "g";
  r.level = seq == "s_dark" ? "dark" : seq;
  r.enhancer = enh;
  r.run = r.seed = run;
  r.folder = "runs/" + seq + "/" + enh + "/run_" + std::to_string(run);
  r.status = RunStatus::Ok;
  r.exit_code = 0;
  r.detail = "exit 0";
  r.cr = cr;
  r.cr_t = cr;
  r.ate_rmse_m = ate;
  if (cr > 0) r.c_ate_rmse_m = ate;
  r.tracked_fraction = cr;
  r.init_time_s = 1.0 + static_cast<double>(run);
  r.ms.enhance = 1.0;
  r.ms.extract = 10.0;
  r.ms.track = 5.0 + static_cast<double>(run);
  r.ms.total = 16.0 + static_cast<double>(run);
  r.est_poses = 100;
  return r;
}

RunRecord bad_run(const std::string& seq, const std::string& enh, size_t run, RunStatus status) {
  RunRecord r;
  r.sequence = seq;
  r.group = "g";
  r.level = seq;
  r.enhancer = enh;
  r.run = r.seed = run;
  r.status = status;
  r.detail = status == RunStatus::Crashed ? "killed by SIGSEGV (Segmentation fault)" : "timed out after 10.0 s";
  r.signal = status == RunStatus::Crashed ? std::optional<int>(11) : std::nullopt;
  return r;
}

// Five runs of (s_dark, none): CR 0.2, 0.9, 0.5, a crash and a timeout; two of (s_dark, sci).
std::vector<RunRecord> hand_made() {
  return {ok_run("s_dark", "none", 1, 0.2, 0.05),         ok_run("s_dark", "none", 2, 0.9, 0.01),
          ok_run("s_dark", "none", 3, 0.5, 0.03),         bad_run("s_dark", "none", 4, RunStatus::Crashed),
          bad_run("s_dark", "none", 5, RunStatus::Timeout), ok_run("s_dark", "sci:medium", 1, 0.7, 0.02),
          ok_run("s_dark", "sci:medium", 2, 0.0, std::nullopt)};
}

}  // namespace

TEST(BenchReport, RangeIsNumpysMedianWithMinAndMax) {
  EXPECT_FALSE(range_of({}).has_value());
  const auto odd = range_of({3.0, 1.0, 2.0});
  EXPECT_DOUBLE_EQ(odd->median, 2.0);
  EXPECT_DOUBLE_EQ(odd->min, 1.0);
  EXPECT_DOUBLE_EQ(odd->max, 3.0);
  EXPECT_EQ(odd->n, 3u);
  EXPECT_DOUBLE_EQ(range_of({4.0, 1.0, 2.0, 3.0})->median, 2.5);
}

TEST(BenchReport, AggregatesMediansAndMinMaxCountingFailuresAsZero) {
  const auto records = hand_made();
  const auto cells = aggregate(records, {"s_dark", "s_lit"}, {"none", "sci:medium"});
  ASSERT_EQ(cells.size(), 4u);
  const Cell& c = cells[0];
  EXPECT_EQ(c.sequence, "s_dark");
  EXPECT_EQ(c.enhancer, "none");
  EXPECT_EQ(c.runs, 5u);
  EXPECT_EQ(c.ok, 3u);
  EXPECT_EQ(c.crashed, 1u);
  EXPECT_EQ(c.timeout, 1u);
  // CR over 0, 0, 0.2, 0.5, 0.9: the crash and the timeout count 0.
  ASSERT_TRUE(c.cr);
  EXPECT_EQ(c.cr->n, 5u);
  EXPECT_DOUBLE_EQ(c.cr->median, 0.2);
  EXPECT_DOUBLE_EQ(c.cr->min, 0.0);
  EXPECT_DOUBLE_EQ(c.cr->max, 0.9);
  // ATE only over the three runs that have one.
  ASSERT_TRUE(c.ate_m);
  EXPECT_EQ(c.ate_m->n, 3u);
  EXPECT_DOUBLE_EQ(c.ate_m->median, 0.03);
  EXPECT_DOUBLE_EQ(c.ate_m->min, 0.01);
  EXPECT_DOUBLE_EQ(c.ate_m->max, 0.05);
  EXPECT_DOUBLE_EQ(c.init_s->median, 3.0);
  EXPECT_DOUBLE_EQ(*c.ms_total, 18.0);  // runs 1-3: 17, 18, 19
  EXPECT_DOUBLE_EQ(*c.ms_extract, 10.0);
  // The median run by CR among those with an ATE: 0.2, 0.5, 0.9 -> the run with 0.5.
  ASSERT_TRUE(c.median_run);
  EXPECT_EQ(records[*c.median_run].run, 3u);

  const Cell& sci = cells[1];
  EXPECT_EQ(sci.runs, 2u);
  EXPECT_DOUBLE_EQ(sci.cr->median, 0.35);
  EXPECT_EQ(sci.ate_m->n, 1u);
  EXPECT_EQ(sci.c_ate_m->n, 1u);
  ASSERT_TRUE(sci.median_run);
  EXPECT_EQ(records[*sci.median_run].run, 1u);

  EXPECT_EQ(cells[2].runs, 0u);  // s_lit: no records
  EXPECT_FALSE(cells[2].cr.has_value());
  EXPECT_FALSE(cells[2].median_run.has_value());
}

TEST(BenchReport, HasTableIAndTheLevelTables) {
  const auto records = hand_made();
  std::vector<MatchRecord> matches(2);
  matches[0].sequence = matches[1].sequence = "s_dark";
  matches[0].enhancer = "none";
  matches[1].enhancer = "sci:medium";
  matches[0].status = RunStatus::Ok;
  matches[0].mean_inliers = 123.44;
  matches[1].status = RunStatus::Crashed;
  ReportContext ctx;
  ctx.suite = "test";
  ctx.command_line = "darkslam bench --suite test";
  ctx.sequences = {{"s_dark", "g", "dark", "/d", "Sim(3)", 10, "/d/groundtruth.txt"}};
  ctx.enhancers = {"none", "sci:medium"};
  ctx.runs_per_cell = 5;
  ctx.planned_runs = 10;
  ctx.planned_matches = 2;
  const auto cells = aggregate(records, {"s_dark"}, ctx.enhancers);
  const std::string md = format_report(ctx, records, matches, cells);
  EXPECT_NE(md.find("## Table I: feature matches"), std::string::npos) << md;
  EXPECT_NE(md.find("| sequence | none | sci:medium |"), std::string::npos) << md;
  EXPECT_NE(md.find("| s_dark (dark) | 123.4 | crashed |"), std::string::npos) << md;
  EXPECT_NE(md.find("| s_dark (dark) | 0.20 (0.00–0.90) †2 | 0.35 (0.00–0.70) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| s_dark (dark) | 0.030 (0.010–0.050) [3/5] | 0.020 [1/2] |"), std::string::npos) << md;
  EXPECT_NE(md.find("SLAM runs: 7 of 10 done (5 ok, 0 failed, 1 crashed, 1 timed out)"), std::string::npos) << md;
  EXPECT_NE(md.find("| s_dark | none | 4 | crashed | killed by SIGSEGV"), std::string::npos) << md;
  EXPECT_NE(md.find("| none | 1.00 | 10.00 | 7.00 | 18.00 | 3 |"), std::string::npos) << md;
  // Every run, with the command that opens it in the viewer.
  EXPECT_NE(md.find("## Viewing the runs"), std::string::npos) << md;
  EXPECT_NE(md.find("| s_dark | none | 2 | `darkslam view runs/s_dark/none/run_2 --gt /d/groundtruth.txt` |"),
            std::string::npos)
      << md;
  size_t views = 0;
  for (size_t p = 0; (p = md.find("`darkslam view ", p)) != std::string::npos; ++p) ++views;
  EXPECT_EQ(views, 5u) << "the 5 runs that finished cleanly: " << md;
}

TEST(BenchReport, CsvHasOneRowPerRunWithItsStatus) {
  const auto records = hand_made();
  const std::string csv = runs_csv(records);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 8);  // header + 7 runs
  EXPECT_EQ(csv.rfind("sequence,group,level,enhancer,run,seed,status,", 0), 0u);
  EXPECT_NE(csv.find("s_dark,g,s_dark,none,4,4,crashed,,11,killed by SIGSEGV (Segmentation fault),"), std::string::npos)
      << csv;
  EXPECT_NE(csv.find("s_dark,g,s_dark,none,5,5,timeout,"), std::string::npos) << csv;
}

TEST(BenchReport, RecordsRoundTripThroughJson) {
  const RunRecord r = hand_made()[0];
  const RunRecord back = run_record_from_json(nlohmann::json::parse(to_json(r).dump()));
  EXPECT_EQ(to_json(back), to_json(r));
  const RunRecord crash = hand_made()[3];
  EXPECT_EQ(to_json(run_record_from_json(nlohmann::json::parse(to_json(crash).dump()))), to_json(crash));
  EXPECT_THROW(run_record_from_json(nlohmann::json::parse("{\"sequence\": \"x\"}")), Error);

  MatchRecord m;
  m.sequence = "s";
  m.enhancer = "none";
  m.status = RunStatus::Ok;
  m.mean_inliers = 3.5;
  EXPECT_EQ(to_json(match_record_from_json(nlohmann::json::parse(to_json(m).dump()))), to_json(m));
}

TEST(BenchReport, ResultsJsonHoldsRunsMatchesAndCells) {
  const auto records = hand_made();
  ReportContext ctx;
  ctx.suite = "test";
  ctx.sequences = {{"s_dark", "g", "dark", "/d", "Sim(3)", 10, "/d/groundtruth.txt"}};
  ctx.enhancers = {"none", "sci:medium"};
  const auto cells = aggregate(records, {"s_dark"}, ctx.enhancers);
  const auto j = results_json(ctx, records, {}, cells);
  EXPECT_EQ(j.at("runs").size(), 7u);
  EXPECT_EQ(j.at("cells").size(), 2u);
  EXPECT_DOUBLE_EQ(j.at("cells")[0].at("cr").at("median").get<double>(), 0.2);
  EXPECT_EQ(j.at("cells")[0].at("median_run").get<int>(), 3);
  EXPECT_EQ(j.at("runs")[3].at("status").get<std::string>(), "crashed");
}

TEST(BenchReport, FailuresAreClassifiedInOrder) {
  RunRecord r = ok_run("s", "none", 1, 0.95, 0.01);
  r.duration_s = 20.0;
  r.init_time_s = 1.0;
  r.untracked_end_s = 0.0;
  r.scale = 1.2;
  EXPECT_EQ(failure_class(r), "");  // CR at or above kFailureCr
  r.cr = 0.5;
  EXPECT_EQ(failure_class(r), "tracked but inaccurate");
  r.scale = -0.8;
  EXPECT_EQ(failure_class(r), "bad scale");
  r.maps = 3;
  EXPECT_EQ(failure_class(r), "lost, new map");
  r.untracked_end_s = 2.5;  // more than 10% of 20 s without an OK frame at the end
  EXPECT_EQ(failure_class(r), "lost for good");
  r.init_time_s = 10.5;  // the first OK frame after half the run
  EXPECT_EQ(failure_class(r), "never initialized");
  r.init_time_s.reset();
  EXPECT_EQ(failure_class(r), "never initialized");
  EXPECT_EQ(failure_class(bad_run("s", "none", 2, RunStatus::Crashed)), "crashed");
  EXPECT_EQ(failure_class(bad_run("s", "none", 2, RunStatus::Timeout)), "timed out");
  EXPECT_EQ(failure_class(bad_run("s", "none", 2, RunStatus::Failed)), "run failed");
  RunRecord no_gt = ok_run("s", "none", 3, 0.0, std::nullopt);
  no_gt.cr.reset();
  EXPECT_EQ(failure_class(no_gt), "");  // not scored: not a failure

  // Counted per cell and listed in the report in class order.
  std::vector<RunRecord> runs = hand_made();
  runs[0].failure = "lost for good";
  runs[2].failure = "never initialized";
  runs[3].failure = "crashed";
  const auto cells = aggregate(runs, {"s_dark"}, {"none", "sci:medium"});
  EXPECT_EQ(cells[0].failures.at("lost for good"), 1u);
  EXPECT_EQ(cells[0].failures.size(), 3u);
  ReportContext ctx;
  ctx.suite = "t";
  ctx.enhancers = {"none", "sci:medium"};
  ctx.sequences = {{"s_dark", "g", "dark", "d", "scoring", 10, ""}};
  const std::string md = format_report(ctx, runs, {}, cells);
  EXPECT_NE(md.find("## Failures by class"), std::string::npos) << md;
  EXPECT_NE(md.find("1 crashed, 1 never initialized, 1 lost for good"), std::string::npos) << md;
  const auto j = results_json(ctx, runs, {}, cells);
  EXPECT_EQ(j["cells"][0]["failures"]["never initialized"], 1);
}

// A mirrored map: with the rotation from orientations the best scale is negative, so the
// alignment refuses it and CR is 0; the record keeps that scale, so the run is classed "bad
// scale" (and not "tracked but inaccurate", as a record without a scale was).
TEST(BenchScore, AMirroredRunKeepsItsNegativeScaleAndIsClassedBadScale) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("darkslam-score-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  PreparedSequence seq;
  seq.sequence.name = "s";
  seq.sequence.scoring.rot_from = eval::RotationSource::Orientations;
  seq.ground_truth = io::Trajectory{};
  std::string est;
  for (int k = 0; k < 100; ++k) {
    const double t = 0.05 * k;
    const Quat q(Eigen::AngleAxisd(0.2 * t, Vec3::UnitY()));
    const Vec3 p(0.2 * t, 0.05 * std::sin(t), 0.0);
    seq.ground_truth->push_back({static_cast<int64_t>(std::llround(t * 1e9)), SE3(q, p)});
    seq.frame_times_ns.push_back(seq.ground_truth->back().t_ns);
    const Vec3 mirrored = -0.5 * p;  // the same turn, the translation against it
    est += fmt::format("{:.6f} {} {} {} {} {} {} {}\n", t, mirrored.x(), mirrored.y(), mirrored.z(), q.x(), q.y(),
                       q.z(), q.w());
  }
  io::write_text_atomic(dir / "trajectory.txt", est);
  io::write_text_atomic(dir / "summary.json",
                 R"({"frames": 100, "frames_tracked": 100, "tracked_fraction": 1.0, "maps": 1, "timing_ms": {}})");
  ChildResult child;
  child.status = ChildStatus::Exited;
  child.exit_code = 0;
  RunRecord r;
  score_run(dir, seq, child, r);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(r.status, RunStatus::Ok);
  ASSERT_TRUE(r.cr.has_value());
  EXPECT_EQ(*r.cr, 0.0);
  ASSERT_TRUE(r.scale.has_value()) << r.note;
  EXPECT_NEAR(*r.scale, -2.0, 1e-6) << "the estimate moved half as far, the other way";
  EXPECT_NE(r.note.find("best scale is -2"), std::string::npos) << r.note;
  r.init_time_s = 0.0;
  r.untracked_end_s = 0.0;
  r.duration_s = 5.0;
  EXPECT_EQ(failure_class(r), "bad scale");
}
