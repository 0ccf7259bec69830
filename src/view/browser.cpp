#include "view/browser.h"

#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <fstream>

#include "common/error.h"
#include "common/shell.h"

namespace fs = std::filesystem;

namespace darkslam::view {
namespace {

std::string command(const ScratchDir& profile, const BrowserOptions& o, const std::string& action, const std::string& url) {
  return fmt::format(
      "{} --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader --hide-scrollbars "
      "--mute-audio --no-first-run --disable-extensions --disable-background-networking --user-data-dir={} "
      "--window-size={},{} --virtual-time-budget={} {} {}",
      shell_quoted(find_chromium().string()), shell_quoted(profile.path().string()), o.width_px, o.height_px,
      o.budget_ms, action, shell_quoted(url));
}

// Runs `cmd`; its exit status, stdout in `out` (stderr to `err_file`).
int run(const std::string& cmd, const fs::path& err_file, std::string& out) {
  return run_shell(cmd + " 2>" + shell_quoted(err_file.string()), out);
}

std::string tail(const fs::path& file, size_t n_chars) {
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return text.size() > n_chars ? "..." + text.substr(text.size() - n_chars) : text;
}

}  // namespace

fs::path find_chromium() {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    size_t start = 0;
    while (start <= dirs.size()) {
      const size_t end = std::min(dirs.find(':', start), dirs.size());
      const fs::path exe = fs::path(dirs.substr(start, end - start)) / name;
      if (!exe.parent_path().empty() && ::access(exe.c_str(), X_OK) == 0) return exe;
      start = end + 1;
    }
  }
  fail("chromium not found on PATH (needed for headless pictures of the viewer): install the Debian package "
       "chromium (scripts/install-deps)");
}

void screenshot(const std::string& url, const fs::path& png, const BrowserOptions& o) {
  ScratchDir profile("darkslam-chromium");
  const fs::path tmp = fs::path(png.string() + fmt::format(".tmp{}.png", getpid()));
  std::string out;
  const int rc = run(command(profile, o, "--screenshot=" + shell_quoted(fs::absolute(tmp).string()), url),
                     profile.path() / "stderr.txt", out);
  std::error_code ec;
  if (rc != 0 || !fs::is_regular_file(tmp, ec) || fs::file_size(tmp, ec) == 0) {
    fs::remove(tmp, ec);
    fail("chromium could not take a picture of {} (exit status {}): {}", url, rc,
         tail(profile.path() / "stderr.txt", 600));
  }
  fs::rename(tmp, png, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail("cannot write {}: {}", png.string(), ec.message());
  }
}

std::string dump_dom(const std::string& url, const BrowserOptions& o) {
  ScratchDir profile("darkslam-chromium");
  std::string dom;
  const int rc = run(command(profile, o, "--dump-dom", url), profile.path() / "stderr.txt", dom);
  if (rc != 0) {
    fail("chromium could not load {} (exit status {}): {}", url, rc, tail(profile.path() / "stderr.txt", 600));
  }
  return dom;
}

}  // namespace darkslam::view
