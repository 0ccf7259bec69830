// Files shipped with DarkSLAM under data/ (the vocabulary, the enhancer models), found from
// where the running code is: the darkslam executable, libdarkslam.so or the Python module.
#pragma once

#include <filesystem>
#include <string>

namespace darkslam {

// data/SUBDIR/NAME, looked for in this order: beside the binary this code is in (build/bin,
// build/lib, build/python: two levels up), its install prefix (PREFIX/bin, PREFIX/lib:
// ../share/darkslam/SUBDIR), `install_dir` when not empty (the configured prefix's), then
// ./data/SUBDIR. Empty when none exists.
std::filesystem::path find_shipped_file(const std::string& subdir, const std::string& name,
                                        const std::filesystem::path& install_dir);

}  // namespace darkslam
