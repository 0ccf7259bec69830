// Running other programs through the shell (gnuplot for plots, chromium for the viewer's
// pictures) and the scratch folders they work in.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace darkslam {

// `s` as one single-quoted shell word (a quote inside becomes '\'').
std::string shell_quoted(std::string_view s);

// Runs `command` through the shell (popen); appends its standard output to `output` and returns
// its exit status (-1 when it could not be started or did not exit). Redirections of standard
// error are the caller's, in `command`.
int run_shell(const std::string& command, std::string& output);

// A fresh folder under the system's temporary directory, "PREFIX-PID-N", removed with everything
// in it when it goes out of scope.
class ScratchDir {
 public:
  explicit ScratchDir(std::string_view prefix);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace darkslam
