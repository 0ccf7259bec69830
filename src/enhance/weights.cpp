#include "enhance/weights.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/data_files.h"
#include "common/error.h"
#include "io/binary.h"

namespace fs = std::filesystem;

namespace darkslam::enhance {

namespace {

std::string shape_text(const std::vector<int64_t>& shape) { return fmt::format("[{}]", fmt::join(shape, ", ")); }

}  // namespace

WeightFile WeightFile::load(const fs::path& manifest) {
  static_assert(std::endian::native == std::endian::little, "weight files are little-endian float32");
  WeightFile w;
  w.manifest_ = manifest;
  std::ifstream in(manifest);
  if (!in) fail("weight manifest {} not found or unreadable", manifest.string());
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    fail("weight manifest {}: not valid JSON ({})", manifest.string(), e.what());
  }
  const auto field = [&](const nlohmann::json& obj, const char* key, const std::string& where) -> const nlohmann::json& {
    if (!obj.is_object() || !obj.contains(key)) fail("weight manifest {}: {} has no \"{}\"", manifest.string(), where, key);
    return obj.at(key);
  };
  try {
    w.model_ = j.value("model", manifest.stem().string());
    const std::string dtype = j.value("dtype", "float32");
    const std::string endian = j.value("endianness", "little");
    if (dtype != "float32" || endian != "little") {
      fail("weight manifest {}: dtype {} ({}-endian) not supported (expected little-endian float32)", manifest.string(),
           dtype, endian);
    }
    w.bin_ = manifest.parent_path() / field(j, "bin", "the manifest").get<std::string>();
    const auto& tensors = field(j, "tensors", "the manifest");
    if (!tensors.is_array()) fail("weight manifest {}: \"tensors\" is not a list", manifest.string());
    for (const auto& t : tensors) {
      Entry e;
      e.name = field(t, "name", "a tensor").get<std::string>();
      const std::string where = fmt::format("tensor {}", e.name);
      e.shape = field(t, "shape", where).get<std::vector<int64_t>>();
      int64_t count = 1;
      for (int64_t d : e.shape) {
        if (d < 0) fail("weight manifest {}: tensor {} has a negative dimension in {}", manifest.string(), e.name, shape_text(e.shape));
        count *= d;
      }
      const int64_t numel = t.contains("numel") ? t.at("numel").get<int64_t>() : count;
      if (numel != count) {
        fail("weight manifest {}: tensor {} has numel {} but shape {} holds {}", manifest.string(), e.name, numel,
             shape_text(e.shape), count);
      }
      e.numel = static_cast<size_t>(count);
      if (t.contains("offset_floats")) {
        e.offset_floats = t.at("offset_floats").get<size_t>();
      } else {
        const auto bytes = field(t, "offset_bytes", where).get<size_t>();
        if (bytes % sizeof(float) != 0) fail("weight manifest {}: tensor {} starts at byte {}, not a float boundary", manifest.string(), e.name, bytes);
        e.offset_floats = bytes / sizeof(float);
      }
      if (std::any_of(w.entries_.begin(), w.entries_.end(), [&](const Entry& x) { return x.name == e.name; })) {
        fail("weight manifest {}: tensor {} listed twice", manifest.string(), e.name);
      }
      w.entries_.push_back(std::move(e));
    }
    std::error_code ec;
    if (!fs::is_regular_file(w.bin_, ec)) fail("weight file {} (named by {}) not found", w.bin_.string(), manifest.string());
    const auto bin_bytes = static_cast<size_t>(fs::file_size(w.bin_, ec));
    if (j.contains("total_bytes")) {
      const auto expected = j.at("total_bytes").get<size_t>();
      if (bin_bytes != expected) {
        fail("weight file {} has {} bytes but {} says {} ({})", w.bin_.string(), bin_bytes, manifest.string(), expected,
             bin_bytes < expected ? "truncated" : "too long");
      }
    }
    if (bin_bytes % sizeof(float) != 0) fail("weight file {}: {} bytes is not a whole number of float32", w.bin_.string(), bin_bytes);
    const bool has_crc = j.contains("bin_crc32");
    const uint32_t expected_crc = has_crc ? j.at("bin_crc32").get<uint32_t>() : 0;
    for (const Entry& e : w.entries_) {
      if ((e.offset_floats + e.numel) * sizeof(float) > bin_bytes) {
        fail("weight file {} is truncated: tensor {} {} needs bytes {}..{}, the file has {}", w.bin_.string(), e.name,
             shape_text(e.shape), e.offset_floats * sizeof(float), (e.offset_floats + e.numel) * sizeof(float), bin_bytes);
      }
    }
    w.data_.resize(bin_bytes / sizeof(float));
    std::ifstream bin(w.bin_, std::ios::binary);
    if (!bin.read(reinterpret_cast<char*>(w.data_.data()), static_cast<std::streamsize>(bin_bytes))) {
      fail("weight file {}: read error", w.bin_.string());
    }
    // The manifest names the data it was written with: a .f32.bin of another export (an
    // interrupted one, or files mixed by hand) of the same size is not loaded as if it matched.
    if (has_crc) {
      const uint32_t crc = io::crc32_of(reinterpret_cast<const uint8_t*>(w.data_.data()), bin_bytes);
      if (crc != expected_crc) {
        fail("weight file {} does not belong to {}: its CRC-32 is {:08x}, the manifest says {:08x} (an interrupted "
             "export, or files of two models mixed)",
             w.bin_.string(), manifest.string(), crc, expected_crc);
      }
    }
  } catch (const nlohmann::json::exception& e) {
    fail("weight manifest {}: unexpected content ({})", manifest.string(), e.what());
  }
  return w;
}

bool WeightFile::has(const std::string& name) const {
  return std::any_of(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.name == name; });
}

std::span<const float> WeightFile::tensor(const std::string& name, const std::vector<int64_t>& shape) const {
  const auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.name == name; });
  if (it == entries_.end()) {
    fail("weight manifest {} has no tensor {} (expected shape {}): not the weights of this model?", manifest_.string(),
         name, shape_text(shape));
  }
  if (it->shape != shape) {
    fail("weight manifest {}: tensor {} has shape {}, expected {}", manifest_.string(), name, shape_text(it->shape),
         shape_text(shape));
  }
  return std::span<const float>(data_.data() + it->offset_floats, it->numel);
}

fs::path resolve_models_dir(const fs::path& configured) {
  if (!configured.empty()) return configured;
  if (const char* env = std::getenv("DARKSLAM_MODELS"); env && *env) return fs::path(env);
  return fs::path("..") / "shared" / "models";
}

WeightFile load_model_weights(const fs::path& models_dir, const std::string& name) {
  const fs::path manifest = models_dir / (name + ".json");
  std::error_code ec;
  if (!fs::is_regular_file(manifest, ec)) {
    fail("weights of {} not found: {} does not exist (give the models folder with --models DIR or DARKSLAM_MODELS)",
         name, manifest.string());
  }
  return WeightFile::load(manifest);
}

fs::path shipped_model_path(const std::string& name) {
#ifdef DARKSLAM_INSTALL_MODELS_DIR
  const fs::path install_dir(DARKSLAM_INSTALL_MODELS_DIR);
#else
  const fs::path install_dir;
#endif
  return find_shipped_file("models", name + ".json", install_dir);
}

}  // namespace darkslam::enhance
