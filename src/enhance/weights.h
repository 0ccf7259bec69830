// Weight files of the learned enhancers: a JSON manifest (name, shape, offset of every tensor,
// the .bin file name and its size) beside a flat little-endian float32 file in PyTorch
// state-dict order (Conv2d weights [out][in / groups][kh][kw]). See ../shared/README.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace darkslam::enhance {

class WeightFile {
 public:
  // Reads the manifest and its .bin (named by the manifest's "bin", relative to it). Error
  // naming the file for a missing file, malformed JSON, a dtype other than little-endian
  // float32, a .bin whose size differs from the manifest's (truncated), or a tensor whose
  // numel does not match its shape or that lies outside the .bin.
  static WeightFile load(const std::filesystem::path& manifest);

  // The tensor `name` with exactly `shape`; Error naming the manifest and the tensor when it is
  // absent or has another shape.
  std::span<const float> tensor(const std::string& name, const std::vector<int64_t>& shape) const;
  bool has(const std::string& name) const;

  const std::filesystem::path& manifest() const { return manifest_; }
  const std::filesystem::path& bin() const { return bin_; }
  const std::string& model() const { return model_; }  // the manifest's "model"

 private:
  struct Entry {
    std::string name;
    std::vector<int64_t> shape;
    size_t offset_floats = 0;
    size_t numel = 0;
  };
  std::filesystem::path manifest_, bin_;
  std::string model_;
  std::vector<Entry> entries_;
  std::vector<float> data_;
};

// The models folder: `configured` when non-empty, else $DARKSLAM_MODELS, else ../shared/models
// relative to the working directory.
std::filesystem::path resolve_models_dir(const std::filesystem::path& configured);
// DIR/NAME.json, with an Error that says where it looked and how to point elsewhere.
WeightFile load_model_weights(const std::filesystem::path& models_dir, const std::string& name);

// A model shipped with DarkSLAM (data/models/NAME.json): beside the binary this code is in
// (build/bin, build/lib, PREFIX/share/darkslam/models), then ./data/models. Empty when absent.
std::filesystem::path shipped_model_path(const std::string& name);

}  // namespace darkslam::enhance
