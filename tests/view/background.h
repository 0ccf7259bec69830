// A command line run in the background for a test (a `darkslam view` or `darkslam run --view`
// server), its output collected in a file; stopped (SIGTERM, then SIGKILL) when the object goes.
#pragma once

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <sys/types.h>

namespace darkslam::test {

class Background {
 public:
  Background(const std::string& command_line, const std::filesystem::path& log);
  ~Background();
  Background(const Background&) = delete;
  Background& operator=(const Background&) = delete;

  std::string output() const;
  // The port of the first "http://127.0.0.1:PORT/" in the output, waiting up to `timeout`;
  // nullopt when the process ended or the time ran out without one.
  std::optional<int> wait_for_port(std::chrono::seconds timeout);
  bool running();
  // Waits for the exit (up to `timeout`); the exit status, or nullopt when still running.
  std::optional<int> wait(std::chrono::seconds timeout);
  // SIGTERM (a darkslam run then ends as after Ctrl-C), and the exit status (nullopt: no exit
  // within `timeout`).
  std::optional<int> stop(std::chrono::seconds timeout);

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  std::filesystem::path log_;
};

}  // namespace darkslam::test
