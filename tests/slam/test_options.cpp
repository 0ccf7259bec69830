// The one table of settings keys (slam::SlamOptions::option_table()): every key reads into its
// own field and nowhere else, values round-trip through their text, errors name file, line and
// key, unknown keys of ours are reported, and README's table is the table's own output.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <tuple>
#include <string>

#include "common/error.h"
#include "io/text.h"
#include "slam/options.h"
#include "support/test_support.h"

using namespace darkslam;
using slam::SlamOptions;

namespace {

std::vector<std::string> shown(const SlamOptions& o) {
  std::vector<std::string> v;
  for (const auto& r : SlamOptions::option_table()) v.push_back(r.show(o));
  return v;
}

// A valid value for row r other than its default (nullopt: none found among the tries).
std::optional<std::string> other_value(const io::OptionRow<SlamOptions>& r, const std::string& def) {
  std::vector<std::string> tries;
  if (r.accepts == "0 or 1") tries = {def == "1" ? "0" : "1"};
  else if (r.key == "DarkSLAM.ba.solver") tries = {def == "ceres" ? "schur" : "ceres"};
  else if (r.key == "ORBextractor.descriptor") tries = {def == "opencv" ? "builtin" : "opencv"};
  else if (r.key == "DarkSLAM.vocabulary") tries = {"none"};
  else {
    const double d = std::stod(def);
    for (double v : {d + 1, d - 1, d * 0.9, d * 1.1, d + 0.05, d - 0.05, d * 0.5}) tries.push_back(fmt::format("{}", v));
  }
  for (const auto& t : tries) {
    io::Settings s;
    s.set(r.key, t);
    try {
      if (r.show(SlamOptions::from(s)) != def) return t;
    } catch (const Error&) {  // out of range, or against a rule between keys
    }
  }
  return std::nullopt;
}

}  // namespace

TEST(Options, EveryKeyIsUniqueAndSetsItsOwnFieldOnly) {
  const auto& table = SlamOptions::option_table();
  ASSERT_GT(table.size(), 90u);
  const std::vector<std::string> defaults = shown(SlamOptions::defaults());
  EXPECT_EQ(shown(SlamOptions::from(io::Settings{})), defaults);
  std::set<std::string> keys, fields;
  for (size_t k = 0; k < table.size(); ++k) {
    const auto& r = table[k];
    EXPECT_TRUE(keys.insert(r.key).second) << "duplicate key " << r.key;
    EXPECT_TRUE(fields.insert(r.field).second) << "two keys set " << r.field;
    EXPECT_FALSE(r.doc.empty()) << r.key;
    const auto value = other_value(r, defaults[k]);
    ASSERT_TRUE(value) << r.key << ": no other valid value found";
    io::Settings s;
    s.set(r.key, *value);
    const std::vector<std::string> got = shown(SlamOptions::from(s));
    for (size_t j = 0; j < table.size(); ++j) {
      if (j == k) continue;
      EXPECT_EQ(got[j], defaults[j]) << "setting " << r.key << ": " << *value << " changed " << table[j].key;
    }
    EXPECT_EQ(got[k], *value) << r.key;
  }
}

TEST(Options, DefaultsRoundTripThroughTheirText) {
  io::Settings s;
  const SlamOptions d = SlamOptions::defaults();
  for (const auto& r : SlamOptions::option_table())
    if (r.key != "DarkSLAM.vocabulary") s.set(r.key, r.show(d));
  EXPECT_EQ(shown(SlamOptions::from(s)), shown(d));
}

// The message SlamOptions::from gives for a settings file with `text` ("no error" when none).
std::string load_error(const std::filesystem::path& file, const std::string& text) {
  test::write_file(file, text);
  try {
    SlamOptions::from(io::Settings::load(file));
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Options, BadValuesNameFileLineKeyAndWhatIsAccepted) {
  test::TempDir dir;
  for (const auto& [file, text, message] :
       {std::tuple{"s.yaml", "Camera.fx: 500\nDarkSLAM:\n  tracking:\n    minInliers: 0\n",
                   "s.yaml:4: DarkSLAM.tracking.minInliers: expected an integer >= 1, got '0'"},
        std::tuple{"t.yaml", "DarkSLAM.relocalization.pnpErrorPx: many\n",
                   "t.yaml:1: DarkSLAM.relocalization.pnpErrorPx: expected a number, got 'many'"},
        // A rule between two keys names the file.
        std::tuple{"f.yaml", "ORBextractor.iniThFAST: 5\nORBextractor.minThFAST: 9\n",
                   "f.yaml: ORB extractor: min_th_fast 9"}}) {
    const std::string error = load_error(dir / file, text);
    EXPECT_NE(error.find(message), std::string::npos) << error;
  }
}

TEST(Options, UnknownKeysOfOursAreReportedWithTheirLine) {
  test::TempDir dir;
  test::write_file(dir / "u.yaml", "Viewer.PointSize: 2\nDarkSLAM.tracking.minInlier: 20\nORBextractor.nFeature: 9\n"
                                   "DarkSLAM.tracking.minInliers: 20\n");
  const auto unknown = SlamOptions::unknown_keys(io::Settings::load(dir / "u.yaml"));
  ASSERT_EQ(unknown.size(), 2u);
  EXPECT_NE(unknown[0].find("u.yaml:2: DarkSLAM.tracking.minInlier"), std::string::npos) << unknown[0];
  EXPECT_NE(unknown[1].find("u.yaml:3: ORBextractor.nFeature"), std::string::npos) << unknown[1];
}

TEST(Options, TheStartUpEchoHasEveryKeyWithItsValue) {
  io::Settings s;
  s.set("DarkSLAM.relocalization.minInliers", "42");
  const std::string echo = SlamOptions::from(s).describe();
  for (const auto& r : SlamOptions::option_table()) {
    const std::string leaf = r.key.substr(r.key.rfind('.') + 1);
    EXPECT_NE(echo.find(leaf + " "), std::string::npos) << r.key << "\n" << echo;
  }
  EXPECT_NE(echo.find("DarkSLAM.relocalization: ratio 0.75"), std::string::npos) << echo;
  EXPECT_NE(echo.find("minInliers 42"), std::string::npos) << echo;
}

// README's settings table is `darkslam options --markdown`: regenerate it with
//   scripts/update-readme-options
TEST(Options, ReadmeTableIsTheTablesOutput) {
  const std::string readme = io::read_file(test::source_dir() / "README.md");
  const std::string begin = "<!-- options-table:begin -->\n", end = "<!-- options-table:end -->";
  const size_t a = readme.find(begin), b = readme.find(end);
  ASSERT_NE(a, std::string::npos) << "README.md has no " << begin;
  ASSERT_NE(b, std::string::npos);
  const std::string table = io::markdown_options(SlamOptions::option_table(), SlamOptions::defaults());
  EXPECT_EQ(readme.substr(a + begin.size(), b - a - begin.size()), table)
      << "README.md's settings table is out of date: run scripts/update-readme-options";
}
