#include "background.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <regex>
#include <thread>

namespace darkslam::test {

Background::Background(const std::string& command_line, const std::filesystem::path& log) : log_(log) {
  const std::string sh = "exec " + command_line + " > '" + log.string() + "' 2>&1";
  pid_ = ::fork();
  if (pid_ == 0) {
    ::execl("/bin/sh", "sh", "-c", sh.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
}

Background::~Background() {
  if (pid_ <= 0 || status_) return;
  ::kill(pid_, SIGTERM);
  if (!wait(std::chrono::seconds(20))) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
}

std::string Background::output() const {
  std::ifstream in(log_);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::optional<int> Background::stop(std::chrono::seconds timeout) {
  if (!status_) ::kill(pid_, SIGTERM);
  return wait(timeout);
}

bool Background::running() { return !wait(std::chrono::seconds(0)); }

std::optional<int> Background::wait(std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!status_) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    if (std::chrono::steady_clock::now() >= end) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return status_;
}

std::optional<int> Background::wait_for_port(std::chrono::seconds timeout) {
  const std::regex url(R"(http://127\.0\.0\.1:(\d+)/)");
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    std::smatch m;
    const std::string out = output();
    if (std::regex_search(out, m, url)) return std::stoi(m[1]);
    if (!running() || std::chrono::steady_clock::now() >= end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

}  // namespace darkslam::test
