// The darkslam executable as a user meets it: help, exit codes, unknown input.
#include <gtest/gtest.h>

#include "support/test_support.h"

using namespace darkslam;

namespace {
std::string exe() { return test::darkslam_exe().string(); }
}  // namespace

TEST(Cli, HelpListsEverySubcommand) {
  const auto r = test::run_command(exe() + " --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* sub : {"run", "enhance", "eval", "matches", "simulate", "render", "vocab", "bench", "view"}) {
    EXPECT_NE(r.output.find(std::string("  ") + sub), std::string::npos) << sub << " missing from:\n" << r.output;
  }
}

TEST(Cli, EverySubcommandDocumentsItsOptions) {
  for (const char* sub : {"run", "enhance", "eval", "matches", "simulate", "render", "vocab", "bench", "view"}) {
    const auto r = test::run_command(exe() + " " + sub + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub << ": " << r.output;
    EXPECT_NE(r.output.find("Options:"), std::string::npos) << sub;
    EXPECT_NE(r.output.find("--"), std::string::npos) << sub;
  }
}

TEST(Cli, UsageErrorsExitTwo) {
  auto r = test::run_command(exe());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("Usage"), std::string::npos) << r.output;
  r = test::run_command(exe() + " fly");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = test::run_command(exe() + " eval --gt a.txt --est b.txt --no-such-option");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no-such-option"), std::string::npos) << r.output;
  r = test::run_command(exe() + " run --out x");  // --dataset missing
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--dataset"), std::string::npos) << r.output;
}

TEST(Cli, RuntimeErrorsExitOneWithTheReason) {
  const auto r = test::run_command(exe() + " eval --gt /no/gt.txt --est /no/est.txt");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("not found: /no/"), std::string::npos) << r.output;
}

TEST(Cli, Version) {
  const auto r = test::run_command(exe() + " --version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("darkslam"), std::string::npos) << r.output;
}
