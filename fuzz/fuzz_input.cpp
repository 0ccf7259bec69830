#include "fuzz_input.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <system_error>

namespace darkslam::fuzz {

namespace {

struct Scratch {
  std::filesystem::path dir;
  Scratch() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "darkslam-fuzz-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) std::abort();
    dir = tmpl;
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

const std::filesystem::path& scratch() {
  static const Scratch s;
  return s.dir;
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
