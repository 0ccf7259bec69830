// A plain folder of images, sorted by name with digit runs compared as numbers
// ("2.png" before "10.png"); timestamps are index / fps.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "io/dataset.h"

namespace fs = std::filesystem;

namespace darkslam::io {

namespace {

bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::string_view da(a.data() + i, ie - i), db(b.data() + j, je - j);
      while (da.size() > 1 && da.front() == '0') da.remove_prefix(1);
      while (db.size() > 1 && db.front() == '0') db.remove_prefix(1);
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      i = ie, j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
  }
  return a.size() - i < b.size() - j || (a.size() - i == b.size() - j && a < b);
}

class FolderDataset : public ImageListDataset {
 public:
  FolderDataset(const fs::path& root, const DatasetOptions& options)
      : ImageListDataset(DatasetKind::Folder, root, options) {
    if (!(options.fps > 0)) {
      fail("folder dataset {} has no timestamps: give the frame rate with --fps", root.string());
    }
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(root)) {
      if (entry.is_regular_file() && is_image_file(entry.path())) names.push_back(entry.path().filename().string());
    }
    if (names.empty()) fail("folder dataset {}: no image files found", root.string());
    std::sort(names.begin(), names.end(), natural_less);
    for (size_t i = 0; i < names.size(); ++i) {
      const auto t_ns = static_cast<int64_t>(std::llround(static_cast<double>(i) * 1e9 / options.fps));
      entries_.push_back({t_ns, fs::path(names[i])});
    }
  }
};

}  // namespace

std::unique_ptr<ImageListDataset> open_folder(const fs::path& root, const DatasetOptions& options) {
  return std::make_unique<FolderDataset>(root, options);
}

}  // namespace darkslam::io
