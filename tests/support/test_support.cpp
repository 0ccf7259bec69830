#include "support/test_support.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>

namespace fs = std::filesystem;

namespace darkslam::test {

fs::path source_dir() { return fs::path(DARKSLAM_SOURCE_DIR); }
fs::path binary_dir() { return fs::path(DARKSLAM_BINARY_DIR); }
fs::path darkslam_exe() { return binary_dir() / "bin" / "darkslam"; }

fs::path shared_dir() {
  if (const char* env = std::getenv("DARKSLAM_SHARED"); env && *env) {
    return fs::is_directory(env) ? fs::path(env) : fs::path();
  }
  const fs::path p = (source_dir() / ".." / "shared").lexically_normal();
  return fs::is_directory(p / "data") ? p : fs::path();
}

fs::path dark_benchmark_dir() {
  if (const char* env = std::getenv("DARKSLAM_DARK_BENCHMARK"); env && *env) return fs::path(env);
  const fs::path shared = shared_dir();
  if (shared.empty()) return {};
  const fs::path out = binary_dir() / "dark-benchmark";
  const char* levels[] = {"shaded", "semidark", "dark", "extreme"};
  auto complete = [&] {
    for (const char* l : levels)
      if (!fs::exists(out / (std::string("fr1_rpy_") + l) / ".complete")) return false;
    return true;
  };
  if (complete()) return out;
  fs::create_directories(out);
  const int fd = open((out / ".lock").c_str(), O_CREAT | O_RDWR, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + (out / ".lock").string());
  flock(fd, LOCK_EX);  // another test process may be building it: wait for it
  if (!complete()) {
    std::string cmd = "'";
    cmd += (shared / "tools" / "make-dark-benchmark").string();
    cmd += "' '";
    cmd += out.string();
    cmd += "'";
    const CommandResult r = run_command(cmd);
    if (r.exit_code != 0 || !complete()) {
      flock(fd, LOCK_UN);
      close(fd);
      throw std::runtime_error("make-dark-benchmark failed: " + r.output);
    }
  }
  flock(fd, LOCK_UN);
  close(fd);
  return out;
}

TempDir::TempDir() {
  std::random_device rd;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "darkslam";
  for (char& c : name)
    if (c == '/') c = '_';
  path_ = fs::temp_directory_path() / ("darkslam-test-" + name + "-" + std::to_string(getpid()) + "-" +
                                       std::to_string(rd() % 100000));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void write_file(const fs::path& file, const std::string& text) {
  if (file.has_parent_path()) fs::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary);
  out << text;
}

CommandResult run_command(const std::string& command_line) {
  CommandResult r;
  const std::string cmd = command_line + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace darkslam::test
