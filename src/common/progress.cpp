#include "common/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace darkslam {

Progress::Progress(std::string label, size_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled), tty_(isatty(STDERR_FILENO) != 0) {}

Progress::~Progress() {
  if (!finished_ && enabled_ && tty_ && last_print_s_ >= 0.0) std::fputc('\n', stderr);
}

void Progress::update(size_t done, const std::string& note) {
  done_ = done;
  if (!enabled_) return;
  const double now = clock_.elapsed_s();
  if (tty_) {
    if (now - last_print_s_ < 0.1 && done != total_) return;
  } else {
    const int decile = total_ > 0 ? static_cast<int>(10 * done / total_) : -1;
    const bool new_decile = total_ > 0 && decile != last_decile_;
    if (!new_decile && now - last_print_s_ < 10.0) return;
    last_decile_ = decile;
  }
  last_print_s_ = now;
  print(done, note, false);
}

void Progress::finish(const std::string& note) {
  if (finished_) return;
  finished_ = true;
  if (enabled_) print(done_, note, true);
}

void Progress::print(size_t done, const std::string& note, bool final_line) {
  const double elapsed = clock_.elapsed_s();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string line;
  if (total_ > 0) {
    const double frac = static_cast<double>(done) / static_cast<double>(total_);
    const double eta = rate > 0 ? static_cast<double>(total_ - std::min(done, total_)) / rate : 0.0;
    line = fmt::format("{}: {}/{} ({:.0f}%) {:.1f}/s, {:.0f} s elapsed", label_, done, total_,
                       100.0 * frac, rate, elapsed);
    if (!final_line) line += fmt::format(", ~{:.0f} s left", eta);
  } else {
    line = fmt::format("{}: {} {:.1f}/s, {:.0f} s elapsed", label_, done, rate, elapsed);
  }
  if (!note.empty()) line += " | " + note;
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

}  // namespace darkslam
