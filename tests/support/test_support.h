// Helpers shared by the test suites.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/error.h"

namespace darkslam::test {

// ../shared beside the repository (or $DARKSLAM_SHARED); empty path when absent.
std::filesystem::path shared_dir();
// The repository root and the build folder.
std::filesystem::path source_dir();
std::filesystem::path binary_dir();
// The darkslam executable built with the tests.
std::filesystem::path darkslam_exe();

// The low-light benchmark levels fr1_rpy_{shaded,semidark,dark,extreme} built by
// ../shared/tools/make-dark-benchmark. $DARKSLAM_DARK_BENCHMARK names an existing copy; otherwise
// they are built once into build/dark-benchmark (about 2 minutes on 2 cores; concurrent tests wait
// on a lock instead of building twice). Empty path when ../shared is absent; throws if the tool fails.
std::filesystem::path dark_benchmark_dir();

// A fresh empty folder for one test, removed when the object goes out of scope.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Writes `text` to `file` (creating parent folders).
void write_file(const std::filesystem::path& file, const std::string& text);

// The message of the darkslam::Error that f() throws, or "(no error)" when it throws none.
template <typename F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// Result of running a command line through the shell.
struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
CommandResult run_command(const std::string& command_line);

}  // namespace darkslam::test

// Skips the current test, with the reason, when ../shared is not there (a user's clone).
#define DARKSLAM_REQUIRE_SHARED()                                                                   \
  do {                                                                                              \
    if (::darkslam::test::shared_dir().empty()) {                                                   \
      GTEST_SKIP() << "../shared not found next to the repository (set DARKSLAM_SHARED to its path);" \
                      " skipping a test that needs the shared data";                                \
    }                                                                                               \
  } while (0)
