// What the fuzz targets share (fuzz/README.md): a scratch folder of this process for the files
// a reader wants, and the rule that darkslam::Error is the only acceptable answer to bad input.
// Anything else that escapes a reader (another exception, a crash, a leak, a hang) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "common/error.h"

namespace darkslam::fuzz {

// A folder made once per process under the system's temporary directory (removed at exit).
const std::filesystem::path& scratch();

// Writes the bytes to `file` (replacing it).
void write_file(const std::filesystem::path& file, std::span<const uint8_t> bytes);

// Overwrites the last four bytes with the little-endian CRC-32 of bytes [8, size - 4), the
// trailer the map and vocabulary writers put there, so that mutated inputs get past the checksum
// to the parser. Inputs shorter than min_size are left as they are.
void write_trailing_crc32(std::vector<uint8_t>& bytes, size_t min_size);

// The input split at its first NUL byte: the text before it, the bytes after (empty when there
// is none). Targets that read two files (a manifest and its weights) take one from each part.
struct TwoParts {
  std::string_view text;
  std::span<const uint8_t> rest;
};
TwoParts split_at_nul(std::span<const uint8_t> bytes);

// Runs a reader on one input: a darkslam::Error (the clear message a user gets) is fine.
template <class F>
void expect_clear_error_at_most(F&& reader) {
  try {
    reader();
  } catch (const darkslam::Error&) {
  }
}

}  // namespace darkslam::fuzz
