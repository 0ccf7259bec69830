#include "view/browser.h"

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "common/error.h"

namespace fs = std::filesystem;

namespace darkslam::view {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// A fresh profile folder, removed when it goes out of scope.
class Profile {
 public:
  Profile() {
    static std::atomic<unsigned> counter{0};
    path_ = fs::temp_directory_path() / fmt::format("darkslam-chromium-{}-{}", getpid(), counter.fetch_add(1));
    fs::create_directories(path_);
  }
  ~Profile() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  Profile(const Profile&) = delete;
  Profile& operator=(const Profile&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string command(const Profile& profile, const BrowserOptions& o, const std::string& action, const std::string& url) {
  return fmt::format(
      "{} --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader --hide-scrollbars "
      "--mute-audio --no-first-run --disable-extensions --disable-background-networking --user-data-dir={} "
      "--window-size={},{} --virtual-time-budget={} {} {}",
      quoted(find_chromium().string()), quoted(profile.path().string()), o.width_px, o.height_px, o.budget_ms,
      action, quoted(url));
}

// Runs `cmd`; its exit status, stdout in `out` (stderr to `err_file`).
int run(const std::string& cmd, const fs::path& err_file, std::string& out) {
  FILE* pipe = popen((cmd + " 2>" + quoted(err_file.string())).c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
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
  Profile profile;
  const fs::path tmp = fs::path(png.string() + fmt::format(".tmp{}.png", getpid()));
  std::string out;
  const int rc = run(command(profile, o, "--screenshot=" + quoted(fs::absolute(tmp).string()), url),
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
  Profile profile;
  std::string dom;
  const int rc = run(command(profile, o, "--dump-dom", url), profile.path() / "stderr.txt", dom);
  if (rc != 0) {
    fail("chromium could not load {} (exit status {}): {}", url, rc, tail(profile.path() / "stderr.txt", 600));
  }
  return dom;
}

}  // namespace darkslam::view
