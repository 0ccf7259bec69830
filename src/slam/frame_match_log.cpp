#include "slam/frame_match_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <type_traits>

#include "common/error.h"

namespace darkslam::slam {
namespace {

static_assert(std::is_trivially_copyable_v<FrameMatch>);

std::string temp_dir(const std::string& dir) {
  if (!dir.empty()) return dir;
  const char* env = std::getenv("TMPDIR");
  return env && *env ? env : "/tmp";
}

}  // namespace

FrameMatchLog::FrameMatchLog(std::string dir) : dir_(std::move(dir)) {}

FrameMatchLog::~FrameMatchLog() {
  if (fd_ >= 0) ::close(fd_);
}

void FrameMatchLog::open() {
  const std::string dir = temp_dir(dir_);
  std::string name = dir + "/darkslam-matches.XXXXXX";
  fd_ = ::mkstemp(name.data());
  if (fd_ < 0) {
    fail("cannot make a temporary file in {} for the tracked frames' matches ({}); set TMPDIR to a writable "
         "folder, or DarkSLAM.refineFramePoses: 0",
         dir, std::strerror(errno));
  }
  ::unlink(name.c_str());  // gone with the process, whatever way it ends
}

FrameMatchLog::Span FrameMatchLog::append(const std::vector<FrameMatch>& matches) {
  Span span{n_, static_cast<uint32_t>(matches.size())};
  if (matches.empty()) return span;
  if (fd_ < 0) open();
  const auto* bytes = reinterpret_cast<const char*>(matches.data());
  size_t left = matches.size() * sizeof(FrameMatch);
  off_t at = static_cast<off_t>(n_ * sizeof(FrameMatch));
  while (left > 0) {
    const ssize_t w = ::pwrite(fd_, bytes, left, at);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) fail("cannot write the tracked frames' matches to a temporary file in {}: {}", temp_dir(dir_), std::strerror(errno));
    bytes += w, left -= static_cast<size_t>(w), at += w;
  }
  n_ += matches.size();
  return span;
}

std::vector<FrameMatch> FrameMatchLog::read(const Span& span) const {
  std::vector<FrameMatch> out(span.count);
  if (span.count == 0) return out;
  if (fd_ < 0 || span.offset + span.count > n_) fail("FrameMatchLog::read: matches {}+{} were not written", span.offset, span.count);
  auto* bytes = reinterpret_cast<char*>(out.data());
  size_t left = out.size() * sizeof(FrameMatch);
  off_t at = static_cast<off_t>(span.offset * sizeof(FrameMatch));
  while (left > 0) {
    const ssize_t r = ::pread(fd_, bytes, left, at);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) fail("cannot read the tracked frames' matches back from their temporary file: {}", r < 0 ? std::strerror(errno) : "end of file");
    bytes += r, left -= static_cast<size_t>(r), at += r;
  }
  return out;
}

}  // namespace darkslam::slam
