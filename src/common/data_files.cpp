#include "common/data_files.h"

#include <dlfcn.h>

#include <vector>

namespace darkslam {

std::filesystem::path find_shipped_file(const std::string& subdir, const std::string& name,
                                        const std::filesystem::path& install_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  std::vector<fs::path> places;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&find_shipped_file), &info) != 0 && info.dli_fname) {
    const fs::path dir = fs::weakly_canonical(fs::path(info.dli_fname), ec).parent_path();
    places.push_back(dir / ".." / ".." / "data" / subdir / name);
    places.push_back(dir / ".." / "share" / "darkslam" / subdir / name);
  }
  if (!install_dir.empty()) places.push_back(install_dir / name);
  places.push_back(fs::current_path(ec) / "data" / subdir / name);
  for (const auto& p : places) {
    if (fs::is_regular_file(p, ec)) return p.lexically_normal();
  }
  return {};
}

}  // namespace darkslam
