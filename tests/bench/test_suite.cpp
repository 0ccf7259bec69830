// Suites: the built-in ones, suite files (YAML and JSON) and their errors, command-line overrides.
#include <gtest/gtest.h>

#include <algorithm>

#include "bench/suite.h"
#include "common/error.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::bench;
namespace fs = std::filesystem;

namespace {

// The ParseError message of loading `text` as a suite file, or "" when it loads.
std::string load_error(const test::TempDir& dir, const std::string& text, const std::string& name = "suite.yaml") {
  test::write_file(dir / name, text);
  try {
    load_suite_file(dir / name);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

const char* kMinimal =
    "enhancers: [none]\n"
    "sequences:\n"
    "  - name: a\n"
    "    dataset: data/a\n";

}  // namespace

TEST(BenchSuite, PaperSuiteHasTheIssuesCells) {
  const Suite s = paper_suite("/shared");
  EXPECT_EQ(s.runs, 5u);
  EXPECT_EQ(s.enhancers, (std::vector<std::string>{"auto", "none", "gamma:2", "gamma:4", "hist", "clahe", "zerodce",
                                                   "zerodcepp", "sci:medium"}));
  ASSERT_EQ(s.sequences.size(), 8u);
  EXPECT_EQ(s.sequences[0].name, "fr1_rpy");
  EXPECT_EQ(s.sequences[0].dataset, "/shared/data/tum_fr1_rpy");
  for (const char* level : {"shaded", "semidark", "dark", "extreme"}) {
    const Sequence* q = s.find(std::string("fr1_rpy_") + level);
    ASSERT_NE(q, nullptr) << level;
    EXPECT_EQ(q->dark_benchmark_level, level);
    EXPECT_EQ(q->group, "fr1_rpy");
    EXPECT_EQ(q->scoring.rot_from, eval::RotationSource::Orientations);
    EXPECT_DOUBLE_EQ(q->scoring.ate_threshold_m, 0.10);
    EXPECT_DOUBLE_EQ(q->scoring.aoe_threshold_deg, 10.0);
    EXPECT_DOUBLE_EQ(q->scoring.max_pose_interval_s, 1.0);
    EXPECT_TRUE(q->scoring.crop_to_frames);
  }
  for (const char* level : {"shaded", "semidark", "dark"}) {
    const Sequence* q = s.find(std::string("room_") + level);
    ASSERT_NE(q, nullptr) << level;
    ASSERT_TRUE(q->render.has_value());
    EXPECT_EQ(q->scoring.rot_from, eval::RotationSource::Positions);
  }
  EXPECT_DOUBLE_EQ(s.find("room_dark")->render->lux, 1.0);
  EXPECT_NO_THROW(s.validate());
}

TEST(BenchSuite, SmokeSuiteIsSmall) {
  const Suite s = smoke_suite();
  EXPECT_NO_THROW(s.validate());
  EXPECT_EQ(s.sequences.size(), 1u);
  EXPECT_LE(s.enhancers.size(), 2u);
  EXPECT_LE(s.runs, 2u);
  EXPECT_TRUE(s.matching.enabled);
  EXPECT_GT(s.matching.max_frames, 0u);
}

TEST(BenchSuite, ReadsEveryKeyOfAYamlFile) {
  test::TempDir dir;
  test::write_file(dir / "suites" / "mine.yaml",
                   "name: mine\n"
                   "runs: 3\n"
                   "max_frames: 200\n"
                   "timeout_s: 90\n"
                   "run_args: [--no-mapping-thread]\n"
                   "enhancers: [none, 'gamma:2', sci:medium]\n"
                   "matching: {step: 2, max_frames: 50}\n"
                   "scoring: {rot_from: orientations}\n"
                   "sequences:\n"
                   "  - name: rpy\n"
                   "    dataset: ../data/tum_fr1_rpy\n"
                   "  - name: rpy_dark\n"
                   "    dark_benchmark: dark\n"
                   "    config: cam.yaml\n"
                   "    group: rpy\n"
                   "    level: dark\n"
                   "    max_frames: 100\n"
                   "    scoring: {ate_threshold: 0.05, aoe_threshold: 5, max_pose_interval: 0.5, crop_to_frames: false}\n"
                   "  - name: room\n"
                   "    render: {preset: semidark, frames: 300, fps: 15, laps: 1, seed: 4}\n"
                   "    scoring: {rot_from: positions}\n"
                   "  - name: other\n"
                   "    dataset: tum:/abs/path\n"
                   "  - name: lit\n"
                   "    render: {lux: 12.5}\n");
  const Suite s = load_suite_file(dir / "suites" / "mine.yaml");
  EXPECT_EQ(s.name, "mine");
  EXPECT_EQ(s.runs, 3u);
  EXPECT_EQ(s.max_frames, 200u);
  EXPECT_DOUBLE_EQ(s.timeout_s, 90.0);
  EXPECT_EQ(s.run_args, std::vector<std::string>{"--no-mapping-thread"});
  EXPECT_EQ(s.enhancers, (std::vector<std::string>{"none", "gamma:2", "sci:medium"}));
  EXPECT_EQ(s.matching.step, 2u);
  EXPECT_EQ(s.matching.max_frames, 50u);
  ASSERT_EQ(s.sequences.size(), 5u);

  const Sequence& rpy = s.sequences[0];
  EXPECT_EQ(rpy.dataset, (dir.path() / "data" / "tum_fr1_rpy").lexically_normal().string());  // relative to the file
  EXPECT_EQ(rpy.group, "rpy");  // defaults: the name
  EXPECT_EQ(rpy.level, "rpy");
  EXPECT_EQ(rpy.scoring.rot_from, eval::RotationSource::Orientations);  // the suite's scoring

  const Sequence& dark = s.sequences[1];
  EXPECT_EQ(dark.dark_benchmark_level, "dark");
  EXPECT_EQ(dark.config, (dir.path() / "suites" / "cam.yaml").lexically_normal());
  EXPECT_EQ(dark.group, "rpy");
  EXPECT_EQ(dark.level, "dark");
  EXPECT_EQ(dark.max_frames, 100u);
  EXPECT_EQ(dark.scoring.rot_from, eval::RotationSource::Orientations);  // kept from the suite's
  EXPECT_DOUBLE_EQ(dark.scoring.ate_threshold_m, 0.05);
  EXPECT_DOUBLE_EQ(dark.scoring.aoe_threshold_deg, 5.0);
  EXPECT_DOUBLE_EQ(dark.scoring.max_pose_interval_s, 0.5);
  EXPECT_FALSE(dark.scoring.crop_to_frames);

  const Sequence& room = s.sequences[2];
  ASSERT_TRUE(room.render.has_value());
  EXPECT_DOUBLE_EQ(room.render->lux, 4.0);
  EXPECT_EQ(room.render->frames, 300);
  EXPECT_DOUBLE_EQ(room.render->fps, 15.0);
  EXPECT_EQ(room.render->laps, 1);
  EXPECT_EQ(room.render->seed, 4u);
  EXPECT_EQ(room.scoring.rot_from, eval::RotationSource::Positions);

  EXPECT_EQ(s.sequences[3].dataset, "tum:/abs/path");
  EXPECT_DOUBLE_EQ(s.sequences[4].render->lux, 12.5);
}

TEST(BenchSuite, ReadsJson) {
  test::TempDir dir;
  test::write_file(dir / "s.json",
                   "{\n"
                   "  \"enhancers\": [\"none\", \"clahe\"],\n"
                   "  \"runs\": 2,\n"
                   "  \"matching\": false,\n"
                   "  \"sequences\": [{\"name\": \"r\", \"render\": {\"preset\": \"dark\", \"frames\": 50}}]\n"
                   "}\n");
  const Suite s = load_suite_file(dir / "s.json");
  EXPECT_EQ(s.name, "s");
  EXPECT_EQ(s.runs, 2u);
  EXPECT_FALSE(s.matching.enabled);
  ASSERT_EQ(s.sequences.size(), 1u);
  EXPECT_EQ(s.sequences[0].render->frames, 50);
}

TEST(BenchSuite, AnUnknownKeyIsNamedWithItsLine) {
  test::TempDir dir;
  EXPECT_EQ(load_error(dir, std::string(kMinimal) + "runz: 3\n"),
            (dir / "suite.yaml").string() + ":5: unknown key 'runz' in the suite (expected one of: name, sequences, "
                                            "enhancers, runs, max_frames, matching, timeout_s, run_args, scoring)");
  const std::string in_sequence = load_error(dir, std::string(kMinimal) + "    levle: dark\n");
  EXPECT_NE(in_sequence.find("suite.yaml:5: unknown key 'levle' in sequence"), std::string::npos) << in_sequence;
  const std::string in_scoring =
      load_error(dir, std::string(kMinimal) + "    scoring:\n      rot_form: orientations\n");
  EXPECT_NE(in_scoring.find("suite.yaml:6: unknown key 'rot_form' in scoring"), std::string::npos) << in_scoring;
  const std::string in_render = load_error(dir,
                                           "enhancers: [none]\nsequences:\n  - name: r\n    render:\n"
                                           "      preset: dark\n      fames: 10\n");
  EXPECT_NE(in_render.find("suite.yaml:6: unknown key 'fames' in render"), std::string::npos) << in_render;
}

TEST(BenchSuite, BadValuesAreNamedWithTheirLine) {
  test::TempDir dir;
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases = {
      {std::string(kMinimal) + "runs: many\n", "suite.yaml:5: runs must be an integer, not 'many'"},
      {std::string(kMinimal) + "runs: 0\n", "suite.yaml:5: runs must be at least 1, not 0"},
      {std::string(kMinimal) + "run_args: --fast\n", "suite.yaml:5: run_args must be a list"},
      {std::string(kMinimal) + "    scoring: {rot_from: sideways}\n",
       "suite.yaml:5: rot_from must be positions or orientations, not 'sideways'"},
      {std::string(kMinimal) + "    scoring: {ate_threshold: -1}\n", "suite.yaml:5: ate_threshold must be positive"},
      {std::string(kMinimal) + "    dark_benchmark: dark\n",
       "suite.yaml:3: sequence a needs exactly one of dataset, dark_benchmark, render"},
      {std::string(kMinimal) + "  - name: a\n    dataset: b\n", "suite.yaml:5: a second sequence named a"},
      {"enhancers: [none, none]\nsequences:\n  - {name: a, dataset: x}\n", "suite.yaml:1: enhancer none is listed twice"},
      {"enhancers: [none]\nsequences:\n  - name: a\n    dark_benchmark: dim\n",
       "suite.yaml:4: dark_benchmark must be shaded, semidark, dark or extreme, not 'dim'"},
      {"enhancers: [none]\nsequences:\n  - name: a\n    render: {preset: dusk}\n", "suite.yaml:4: unknown"},
      {"enhancers: [none]\nsequences:\n  - name: a\n    render: {frames: 9}\n",
       "suite.yaml:4: render needs preset (bright, shaded, semidark, dark) or lux"},
      {"enhancers: [none]\nsequences:\n  - dataset: x\n", "suite.yaml:3: sequence without a name"},
      {"enhancers: [none]\nsequences:\n  - {name: ../up, dataset: x}\n", "must be a plain folder name"},
      {"enhancers: [none]\nsequences: []\n", "suite.yaml:2: sequences must be a non-empty list"},
      {"sequences:\n  - {name: a, dataset: x}\n", "suite.yaml:1: the suite needs enhancers"},
      {"enhancers: [none\nsequences: x\n", "suite.yaml:2:"},  // malformed YAML: yaml-cpp's message and line
      {"- just\n- a list\n", "suite.yaml:1: a suite file is a mapping"},
  };
  for (const auto& c : cases) {
    const std::string e = load_error(dir, c.text);
    EXPECT_NE(e.find(c.expected), std::string::npos) << "suite:\n" << c.text << "error: " << e;
  }
}

TEST(BenchSuite, LoadSuiteKnowsTheBuiltInNamesAndFiles) {
  EXPECT_EQ(load_suite("paper", "/s").name, "paper");
  EXPECT_EQ(load_suite("smoke", "/s").name, "smoke");
  try {
    load_suite("no-such-suite", "/s");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("neither a built-in suite (paper, smoke, general) nor a suite file"), std::string::npos)
        << e.what();
  }
}

TEST(BenchSuite, DatasetOverridesSelectByNameAndAddSpecs) {
  Suite s = paper_suite("/shared");
  SuiteOverrides o;
  o.datasets = {"fr1_rpy_dark", "room_dark", "/data/my_seq", "/data/other/my_seq/"};
  o.config = "/cam.yaml";
  o.scoring.rot_from = eval::RotationSource::Orientations;
  o.runs = 1;
  apply_overrides(s, o);
  ASSERT_EQ(s.sequences.size(), 4u);
  EXPECT_EQ(s.sequences[0].name, "fr1_rpy_dark");
  EXPECT_EQ(s.sequences[1].name, "room_dark");
  EXPECT_EQ(s.sequences[2].name, "my_seq");
  EXPECT_EQ(s.sequences[2].dataset, "/data/my_seq");
  EXPECT_EQ(s.sequences[2].config, fs::path("/cam.yaml"));
  EXPECT_EQ(s.sequences[2].scoring.rot_from, eval::RotationSource::Orientations);
  EXPECT_EQ(s.sequences[3].name, "my_seq_2");  // names stay unique
  EXPECT_EQ(s.runs, 1u);
  EXPECT_EQ(s.enhancers.size(), 9u);  // untouched

  Suite added = paper_suite("/shared");
  SuiteOverrides only_new;
  only_new.datasets = {"tum:/data/x"};
  apply_overrides(added, only_new);
  EXPECT_EQ(added.sequences.size(), 9u);  // nothing selected: the suite's stay
  EXPECT_EQ(added.sequences.back().name, "x");
}

TEST(BenchSuite, EnhancerOverridesSelectKnownAndAddOthers) {
  Suite s = paper_suite("/shared");
  SuiteOverrides add;
  add.enhancers = {"onnx:/m/egan.onnx,preset=enlightengan"};
  apply_overrides(s, add);
  EXPECT_EQ(s.enhancers.size(), 10u);
  EXPECT_EQ(s.enhancers.back(), "onnx:/m/egan.onnx,preset=enlightengan");

  Suite t = paper_suite("/shared");
  SuiteOverrides select;
  select.enhancers = {"sci:medium", "none", "clahe:clip=3"};
  select.no_matching = true;
  apply_overrides(t, select);
  EXPECT_EQ(t.enhancers, (std::vector<std::string>{"sci:medium", "none", "clahe:clip=3"}));
  EXPECT_FALSE(t.matching.enabled);
}

TEST(BenchSuite, MaxFramesOverrideReplacesEverySequencesLimit) {
  Suite s = smoke_suite();
  s.sequences[0].max_frames = 30;
  SuiteOverrides o;
  o.max_frames = 80;
  apply_overrides(s, o);
  EXPECT_EQ(s.max_frames, 80u);
  EXPECT_EQ(s.sequences[0].max_frames, 0u);
}

TEST(BenchSuite, EnhancerSlugsAreFolderNames) {
  EXPECT_EQ(enhancer_slug("gamma:2"), "gamma_2");
  EXPECT_EQ(enhancer_slug("clahe:clip=2,tiles=8"), "clahe_clip=2_tiles=8");
  EXPECT_EQ(enhancer_slug("sci:medium+denoise=bilateral"), "sci_medium_denoise=bilateral");
  const std::string a = enhancer_slug("onnx:/very/long/path/to/some/model/directory/enlighten_gan_a.onnx");
  const std::string b = enhancer_slug("onnx:/very/long/path/to/some/model/directory/enlighten_gan_b.onnx");
  EXPECT_NE(a, b);
  EXPECT_LE(a.size(), 48u);
  EXPECT_EQ(a.find('/'), std::string::npos);
}

TEST(BenchSuite, ValidateRejectsBrokenSuites) {
  Suite s = smoke_suite();
  s.sequences.push_back(s.sequences[0]);
  EXPECT_THROW(s.validate(), Error);  // duplicate name
  Suite t = smoke_suite();
  t.runs = 0;
  EXPECT_THROW(t.validate(), Error);
  Suite u = smoke_suite();
  u.sequences[0].dataset = "/x";  // two sources
  EXPECT_THROW(u.validate(), Error);
  Suite v = smoke_suite();
  v.enhancers.clear();
  EXPECT_THROW(v.validate(), Error);
}

TEST(BenchSuite, GeneralSuiteDrawsItsRenderSeedsFromTheStatedRange) {
  const Suite a = general_suite("/shared", 7), b = general_suite("/shared", 7), c = general_suite("/shared", 8);
  EXPECT_EQ(a.enhancers, (std::vector<std::string>{"auto", "none", "sci:medium", "learned:darkslam_gan"}));
  EXPECT_EQ(a.runs, 5u);
  EXPECT_FALSE(a.matching.enabled);
  ASSERT_EQ(a.sequences.size(), 15u + 10u + 5u);
  size_t rooms = 0, simulated = 0, differing = 0;
  for (size_t i = 0; i < a.sequences.size(); ++i) {
    const Sequence& s = a.sequences[i];
    if (s.render) {
      ++rooms;
      EXPECT_GE(s.render->seed, kGeneralRenderSeeds.first);
      EXPECT_LE(s.render->seed, kGeneralRenderSeeds.second);
      EXPECT_EQ(s.render->frames, 800);
      EXPECT_EQ(s.render->laps, 2);
      EXPECT_EQ(s.render->seed, b.sequences[i].render->seed);  // the same draw seed, the same renders
      differing += s.render->seed != c.sequences[i].render->seed;
    }
    if (s.simulate) {
      ++simulated;
      EXPECT_EQ(s.scoring.rot_from, eval::RotationSource::Orientations) << s.name;
      EXPECT_NE(s.simulate->dataset.find("/shared/data/"), std::string::npos);
    }
  }
  EXPECT_EQ(rooms, 15u);
  EXPECT_EQ(simulated, 8u);
  EXPECT_GT(differing, 10u);
  const Sequence* outward = a.find("room_outward_0.3lx");
  ASSERT_NE(outward, nullptr);
  EXPECT_EQ(outward->render->gaze, "outward");
  EXPECT_DOUBLE_EQ(outward->render->lux, 0.3);
  EXPECT_EQ(outward->group, "room_outward");
  ASSERT_NE(a.find("kitti_seq1_extreme"), nullptr);
  EXPECT_EQ(a.find("kitti_seq1_extreme")->simulate->preset, "extreme");
  ASSERT_NE(a.find("fr1_rpy_dark"), nullptr);
  EXPECT_NO_THROW(a.validate());
  EXPECT_EQ(load_suite("general", "/shared", 7).sequences.size(), a.sequences.size());
}

TEST(BenchSuite, ReadsGazeAndSimulatedSources) {
  test::TempDir dir;
  test::write_file(dir / "s.yaml", "enhancers: [none]\nsequences:\n"
                                   "  - {name: r, render: {preset: dark, gaze: forward}}\n"
                                   "  - {name: k, simulate: {dataset: data/kitti, preset: semidark, seed: 3}}\n");
  const Suite s = load_suite_file(dir / "s.yaml");
  ASSERT_EQ(s.sequences.size(), 2u);
  EXPECT_EQ(s.sequences[0].render->gaze, "forward");
  ASSERT_TRUE(s.sequences[1].simulate);
  EXPECT_EQ(s.sequences[1].simulate->dataset, (dir.path() / "data/kitti").string());
  EXPECT_EQ(s.sequences[1].simulate->preset, "semidark");
  EXPECT_EQ(s.sequences[1].simulate->seed, 3u);
  EXPECT_EQ(render_from_key(render_key(*s.sequences[0].render)).gaze, "forward");
  EXPECT_EQ(simulate_from_key(simulate_key(*s.sequences[1].simulate)).seed, 3u);

  EXPECT_NE(load_error(dir, "enhancers: [none]\nsequences:\n  - {name: r, render: {preset: dark, gaze: up}}\n")
                .find("suite.yaml:3"), std::string::npos);
  const std::string bad_preset =
      load_error(dir, "enhancers: [none]\nsequences:\n  - name: k\n    simulate: {dataset: d, preset: dim}\n");
  EXPECT_NE(bad_preset.find("suite.yaml:4"), std::string::npos) << bad_preset;
  EXPECT_NE(load_error(dir, "enhancers: [none]\nsequences:\n  - name: k\n    simulate: {preset: dark}\n")
                .find("simulate needs dataset"), std::string::npos);
  EXPECT_NE(load_error(dir, "enhancers: [none]\nsequences:\n  - name: k\n    dataset: d\n    simulate: {dataset: d, preset: dark}\n")
                .find("exactly one of dataset, dark_benchmark, render, simulate"), std::string::npos);
}
