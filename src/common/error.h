// Errors that reach the user. Throw darkslam::Error for anything caused by input or environment
// (missing file, malformed line, unknown option value); the CLI prints its message and exits 1.
#pragma once

#include <fmt/format.h>

#include <filesystem>
#include <stdexcept>
#include <string>

namespace darkslam {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// Error at a position in a text file: "FILE:LINE: what (expected ...)".
class ParseError : public Error {
 public:
  ParseError(const std::filesystem::path& file, size_t line, const std::string& what);
  const std::filesystem::path& file() const { return file_; }
  size_t line() const { return line_; }

 private:
  std::filesystem::path file_;
  size_t line_;
};

template <typename... Args>
[[noreturn]] void fail(fmt::format_string<Args...> format, Args&&... args) {
  throw Error(fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace darkslam
