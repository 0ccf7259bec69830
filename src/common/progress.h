// Progress for long runs, on stderr. On a terminal the line is redrawn in place; otherwise
// (CI logs, pipes) a line is printed every 10% or every 10 s, whichever comes first.
#pragma once

#include <cstddef>
#include <string>

#include "common/timer.h"

namespace darkslam {

class Progress {
 public:
  // total = 0 means unknown (e.g. a video without a frame count).
  Progress(std::string label, size_t total, bool enabled = true);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void update(size_t done, const std::string& note = "");
  void finish(const std::string& note = "");

 private:
  void print(size_t done, const std::string& note, bool final_line);

  std::string label_;
  size_t total_;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
  Stopwatch clock_;
  double last_print_s_ = -1.0;
  int last_decile_ = -1;
  size_t done_ = 0;
};

}  // namespace darkslam
