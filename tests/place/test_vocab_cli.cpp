// darkslam vocab end to end: training on a handful of frames, determinism, info, exit codes.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <fstream>

#include "place/vocabulary.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using darkslam::test::run_command;

namespace {

std::string exe() { return test::darkslam_exe().string(); }

std::string rpy() { return (test::shared_dir() / "data" / "tum_fr1_rpy").string(); }

std::vector<char> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

// Six frames spread over the sequence, k = 5, L = 3: twice with one seed gives the same file.
TEST(VocabCli, TrainIsDeterministicAndInfoShowsIt) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  const std::string train = fmt::format("{} vocab train --images {} --max-images 6 --features 500 --k 5 --depth 3 --seed 9",
                                        exe(), rpy());
  const auto a = run_command(train + fmt::format(" --out {}", (dir / "a.dsv").string()));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  EXPECT_NE(a.output.find("extracting features"), std::string::npos) << a.output;  // progress
  EXPECT_NE(a.output.find("clustering level 3/3"), std::string::npos) << a.output;
  const auto b = run_command(train + fmt::format(" --out {} -q", (dir / "b.dsv").string()));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(b.output.find("extracting features"), std::string::npos) << b.output;
  const auto bytes = read_bytes(dir / "a.dsv");
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(bytes, read_bytes(dir / "b.dsv"));
  const auto v = place::Vocabulary::load(dir / "a.dsv");
  EXPECT_EQ(v.k(), 5);
  EXPECT_EQ(v.depth(), 3);
  EXPECT_EQ(v.training().images, 6u);
  EXPECT_EQ(v.training().seed, 9u);
  EXPECT_GT(v.n_words(), 100u);
  EXPECT_NE(v.training().description.find("tum_fr1_rpy (6 of 723 images)"), std::string::npos)
      << v.training().description;

  const std::string other_seed = train.substr(0, train.rfind("--seed")) + "--seed 10";
  const auto c = run_command(other_seed + fmt::format(" -q --out {}", (dir / "c.dsv").string()));
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(bytes, read_bytes(dir / "c.dsv"));

  const auto info = run_command(fmt::format("{} vocab info {} --time --repeats 2", exe(), (dir / "a.dsv").string()));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("k (branching)      5"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("L (depth)          3"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find(fmt::format("words              {}", v.n_words())), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("load time"), std::string::npos) << info.output;
}

// A plain folder of images works as a source too, next to a dataset.
TEST(VocabCli, TrainsOnAFolderOfImages) {
  DARKSLAM_REQUIRE_SHARED();
  test::TempDir dir;
  fs::create_directories(dir / "imgs");
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(rpy()) / "rgb")) {
    if (n++ % 150 == 0) fs::copy_file(e.path(), dir / "imgs" / e.path().filename());
  }
  const auto r = run_command(fmt::format("{} vocab train --images {} --features 300 --k 4 --depth 2 -q --out {}",
                                         exe(), (dir / "imgs").string(), (dir / "f.dsv").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto v = place::Vocabulary::load(dir / "f.dsv");
  EXPECT_EQ(v.training().images, 5u);
  EXPECT_EQ(v.n_words(), 16u);
}

TEST(VocabCli, UsageErrorsExit2AndRuntimeErrorsExit1) {
  test::TempDir dir;
  EXPECT_EQ(run_command(exe() + " vocab").exit_code, 2);
  EXPECT_EQ(run_command(exe() + " vocab train --out x.dsv").exit_code, 2);           // no --images
  EXPECT_EQ(run_command(exe() + " vocab train --images . --k ten --out x.dsv").exit_code, 2);
  EXPECT_EQ(run_command(exe() + " vocab info").exit_code, 2);
  EXPECT_EQ(run_command(exe() + " vocab frobnicate").exit_code, 2);
  for (const char* sub : {"train", "info"}) {
    const auto help = run_command(fmt::format("{} vocab {} --help", exe(), sub));
    EXPECT_EQ(help.exit_code, 0) << help.output;
    EXPECT_NE(help.output.find("Options:"), std::string::npos) << help.output;
  }
  const auto train_help = run_command(exe() + " vocab train --help").output;
  for (const char* option : {"--images", "--out", "--k", "--depth", "--features", "--max-images", "--seed",
                             "--max-iterations", "--weighting", "--config", "--quiet"}) {
    EXPECT_NE(train_help.find(option), std::string::npos) << option << " missing from\n" << train_help;
  }

  const auto missing = run_command(fmt::format("{} vocab info {}", exe(), (dir / "none.dsv").string()));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("not found"), std::string::npos) << missing.output;

  test::write_file(dir / "bad.dsv", "DSLAMVOC and then nothing sensible");
  const auto bad = run_command(fmt::format("{} vocab info {}", exe(), (dir / "bad.dsv").string()));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("bad.dsv"), std::string::npos) << bad.output;

  const auto no_images = run_command(fmt::format("{} vocab train --images {} --out {}", exe(),
                                                 (dir / "nowhere").string(), (dir / "x.dsv").string()));
  EXPECT_EQ(no_images.exit_code, 1);
  EXPECT_NE(no_images.output.find("not found"), std::string::npos) << no_images.output;
  const auto bad_k = run_command(fmt::format("{} vocab train --images {} --k 1 --out {}", exe(), dir.path().string(),
                                             (dir / "x.dsv").string()));
  EXPECT_EQ(bad_k.exit_code, 1);
  EXPECT_NE(bad_k.output.find("k = 1"), std::string::npos) << bad_k.output;
  EXPECT_FALSE(fs::exists(dir / "x.dsv"));
}
