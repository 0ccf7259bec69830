#include "fuzz_input.h"

#include <cstdlib>
#include <fstream>
#include <string>

#include "common/shell.h"
#include "io/binary.h"

namespace darkslam::fuzz {

const std::filesystem::path& scratch() {
  static const ScratchDir s("darkslam-fuzz");
  return s.path();
}

void write_trailing_crc32(std::vector<uint8_t>& bytes, size_t min_size) {
  if (bytes.size() < min_size || bytes.size() < 12) return;
  const uint32_t crc = io::crc32_of(bytes.data() + 8, bytes.size() - 12);
  for (size_t k = 0; k < 4; ++k) bytes[bytes.size() - 4 + k] = static_cast<uint8_t>(crc >> (8 * k));
}

void write_file(const std::filesystem::path& file, std::span<const uint8_t> bytes) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) std::abort();  // the scratch folder itself failed: not a finding about the reader
}

TwoParts split_at_nul(std::span<const uint8_t> bytes) {
  size_t i = 0;
  while (i < bytes.size() && bytes[i] != 0) ++i;
  TwoParts p;
  p.text = std::string_view(reinterpret_cast<const char*>(bytes.data()), i);
  if (i < bytes.size()) p.rest = bytes.subspan(i + 1);
  return p;
}

}  // namespace darkslam::fuzz
