// The weight loader on small manifests and .bin files written here.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <fstream>

#include "common/error.h"
#include "enhance/enhancer.h"
#include "enhance/weights.h"
#include "io/binary.h"
#include "io/text.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using namespace darkslam::enhance;
using ::testing::HasSubstr;

namespace {

struct FixtureTensor {
  std::string name;
  std::vector<int64_t> shape;
};

// Writes DIR/NAME.json and DIR/NAME.f32.bin; tensor i holds the values i*1000 + 0, 1, 2, ...
// `drop_bytes` cuts the end off the .bin after the manifest was written.
fs::path write_weights(const fs::path& dir, const std::string& name, const std::vector<FixtureTensor>& tensors,
                       size_t drop_bytes = 0, bool with_total = true) {
  nlohmann::json j;
  j["model"] = name;
  j["bin"] = name + ".f32.bin";
  j["dtype"] = "float32";
  j["endianness"] = "little";
  std::vector<float> data;
  for (size_t i = 0; i < tensors.size(); ++i) {
    int64_t n = 1;
    for (int64_t d : tensors[i].shape) n *= d;
    j["tensors"].push_back({{"name", tensors[i].name},
                            {"shape", tensors[i].shape},
                            {"numel", n},
                            {"offset_bytes", data.size() * 4},
                            {"offset_floats", data.size()}});
    for (int64_t k = 0; k < n; ++k) data.push_back(static_cast<float>(i * 1000 + k));
  }
  if (with_total) j["total_bytes"] = data.size() * 4;
  fs::create_directories(dir);
  test::write_file(dir / (name + ".json"), j.dump(1));
  std::ofstream bin(dir / (name + ".f32.bin"), std::ios::binary);
  bin.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * 4 - drop_bytes));
  return dir / (name + ".json");
}

std::string load_error(const fs::path& manifest) {
  try {
    WeightFile::load(manifest);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error loading " << manifest;
  return "";
}

const std::vector<FixtureTensor> kTwo{{"conv.weight", {2, 1, 3, 3}}, {"conv.bias", {2}}};

}  // namespace

TEST(WeightFile, LoadsTensorsByNameAndShape) {
  test::TempDir dir;
  const WeightFile w = WeightFile::load(write_weights(dir.path(), "tiny", kTwo));
  EXPECT_EQ(w.model(), "tiny");
  const auto weight = w.tensor("conv.weight", {2, 1, 3, 3});
  ASSERT_EQ(weight.size(), 18u);
  EXPECT_EQ(weight[0], 0.0f);
  EXPECT_EQ(weight[17], 17.0f);
  const auto bias = w.tensor("conv.bias", {2});
  ASSERT_EQ(bias.size(), 2u);
  EXPECT_EQ(bias[1], 1001.0f);
  EXPECT_TRUE(w.has("conv.bias"));
  EXPECT_FALSE(w.has("conv.running_var"));
}

TEST(WeightFile, WrongNameOrShapeNamesFileAndTensor) {
  test::TempDir dir;
  const fs::path manifest = write_weights(dir.path(), "tiny", kTwo);
  const WeightFile w = WeightFile::load(manifest);
  try {
    w.tensor("conv.wieght", {2, 1, 3, 3});
    FAIL() << "no error for a missing tensor";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(manifest.string()));
    EXPECT_THAT(e.what(), HasSubstr("no tensor conv.wieght"));
  }
  try {
    w.tensor("conv.weight", {2, 3, 3, 3});
    FAIL() << "no error for a wrong shape";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("tensor conv.weight has shape [2, 1, 3, 3], expected [2, 3, 3, 3]"));
  }
}

TEST(WeightFile, MissingFilesAreNamed) {
  test::TempDir dir;
  EXPECT_THAT(load_error(dir / "absent.json"), HasSubstr("absent.json not found"));
  const fs::path manifest = write_weights(dir.path(), "tiny", kTwo);
  fs::remove(dir / "tiny.f32.bin");
  EXPECT_THAT(load_error(manifest), HasSubstr("tiny.f32.bin (named by"));
  try {
    make_enhancer("zerodce", EnhancerOptions{dir.path()});
    FAIL() << "no error without weights";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir / "zerodce.json").string()));
    EXPECT_THAT(e.what(), HasSubstr("--models"));
  }
}

TEST(WeightFile, TruncatedBinIsReported) {
  test::TempDir dir;
  // Against the manifest's total_bytes.
  EXPECT_THAT(load_error(write_weights(dir / "a", "tiny", kTwo, 4)), HasSubstr("has 76 bytes but"));
  EXPECT_THAT(load_error(write_weights(dir / "a", "tiny", kTwo, 4)), HasSubstr("truncated"));
  // Without total_bytes: the first tensor that does not fit is named.
  const std::string m = load_error(write_weights(dir / "b", "tiny", kTwo, 4, false));
  EXPECT_THAT(m, HasSubstr("truncated: tensor conv.bias [2]"));
  EXPECT_THAT(m, HasSubstr("tiny.f32.bin"));
}

TEST(WeightFile, MalformedManifestsAreReported) {
  test::TempDir dir;
  test::write_file(dir / "bad.json", "{ not json");
  EXPECT_THAT(load_error(dir / "bad.json"), HasSubstr("not valid JSON"));
  test::write_file(dir / "nobin.json", R"({"tensors": []})");
  EXPECT_THAT(load_error(dir / "nobin.json"), HasSubstr("has no \"bin\""));
  test::write_file(dir / "half.json", R"({"bin": "x.bin", "dtype": "float16", "tensors": []})");
  EXPECT_THAT(load_error(dir / "half.json"), HasSubstr("dtype float16"));
  const fs::path manifest = write_weights(dir / "n", "tiny", kTwo);
  auto j = nlohmann::json::parse(std::ifstream(manifest));
  j["tensors"][1]["numel"] = 3;
  test::write_file(manifest, j.dump());
  EXPECT_THAT(load_error(manifest), HasSubstr("tensor conv.bias has numel 3 but shape [2] holds 2"));
}

// A model whose manifest lacks one of its tensors fails at construction, naming it.
TEST(WeightFile, ModelsCheckTheirTensors) {
  test::TempDir dir;
  std::vector<FixtureTensor> sci{{"enhance.in_conv.0.weight", {3, 3, 3, 3}},
                                 {"enhance.in_conv.0.bias", {3}},
                                 {"enhance.conv.0.weight", {3, 3, 3, 3}},
                                 {"enhance.conv.0.bias", {3}},
                                 {"enhance.conv.1.weight", {3}},
                                 {"enhance.conv.1.bias", {3}},
                                 {"enhance.conv.1.running_mean", {3}},
                                 {"enhance.conv.1.running_var", {3}},
                                 {"enhance.out_conv.0.weight", {3, 3, 3, 3}},
                                 {"enhance.out_conv.0.bias", {3}}};
  write_weights(dir.path(), "sci_easy", sci);
  const auto e = make_enhancer("sci:easy", EnhancerOptions{dir.path()});  // complete: loads
  EXPECT_EQ(e->spec(), "sci:level=easy");

  sci[8].shape = {3, 16, 3, 3};
  write_weights(dir.path(), "sci_easy", sci);
  try {
    make_enhancer("sci:easy", EnhancerOptions{dir.path()});
    FAIL() << "no error for a wrong shape";
  } catch (const Error& e2) {
    EXPECT_THAT(e2.what(), HasSubstr("sci_easy.json: tensor enhance.out_conv.0.weight has shape [3, 16, 3, 3]"));
  }
  sci.erase(sci.begin() + 6);  // running_mean
  write_weights(dir.path(), "sci_easy", sci);
  try {
    make_enhancer("sci:easy", EnhancerOptions{dir.path()});
    FAIL() << "no error for a missing tensor";
  } catch (const Error& e3) {
    EXPECT_THAT(e3.what(), HasSubstr("no tensor enhance.conv.1.running_mean"));
  }
}

TEST(WeightFile, ModelsDirFromOptionsThenEnvironment) {
  EXPECT_EQ(resolve_models_dir("/some/dir"), fs::path("/some/dir"));
  const char* old = std::getenv("DARKSLAM_MODELS");
  const std::string saved = old ? old : "";
  setenv("DARKSLAM_MODELS", "/from/env", 1);
  EXPECT_EQ(resolve_models_dir(""), fs::path("/from/env"));
  unsetenv("DARKSLAM_MODELS");
  EXPECT_EQ(resolve_models_dir(""), fs::path("../shared/models"));
  if (old) setenv("DARKSLAM_MODELS", saved.c_str(), 1);
}

// The shipped enhancer (data/models/darkslam_gan, darkslam train-enhancer): found by name, says
// how it was trained, and lifts a dark frame towards mid-grey without clipping it.
TEST(WeightFile, ShippedModelLoadsByNameAndBrightens) {
  const auto manifest = darkslam::enhance::shipped_model_path("darkslam_gan");
  ASSERT_FALSE(manifest.empty()) << "data/models/darkslam_gan.json not found";
  std::ifstream in(manifest);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("model"), "darkslam-curve-gan");
  EXPECT_NE(j.at("provenance").at("command").get<std::string>().find("train-enhancer"), std::string::npos);
  auto e = darkslam::enhance::make_enhancer("learned:darkslam_gan");
  cv::Mat dark(240, 320, CV_8UC1);
  cv::randu(dark, 0, 16);  // a dark, textured frame (mean 7.5 DN)
  darkslam::enhance::EnhanceOutput out;
  e->apply(dark, out);
  ASSERT_EQ(out.gray.size(), dark.size());
  const double mean = cv::mean(out.gray)[0];
  EXPECT_GT(mean, 3.0 * cv::mean(dark)[0]);
  EXPECT_LT(mean, 200.0);
}

// The manifest's bin_crc32 (written by darkslam train-enhancer) ties it to its data: a .bin of
// another export of the same size is refused, the matching one loads.
TEST(WeightFile, ABinOfAnotherExportIsRefusedByItsCrc) {
  test::TempDir dir;
  const fs::path manifest = write_weights(dir.path(), "m", {{"a", {2, 3}}});
  std::vector<float> data(6);
  for (int k = 0; k < 6; ++k) data[static_cast<size_t>(k)] = static_cast<float>(k);  // what write_weights wrote
  auto j = nlohmann::json::parse(io::read_file(manifest));
  j["bin_crc32"] = io::crc32_of(reinterpret_cast<const uint8_t*>(data.data()), data.size() * 4);
  test::write_file(manifest, j.dump(1));
  EXPECT_NO_THROW(WeightFile::load(manifest));
  data[5] = 42.0f;  // the same size, other weights
  std::ofstream(dir / "m.f32.bin", std::ios::binary)
      .write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * 4));
  EXPECT_THAT(load_error(manifest), HasSubstr("does not belong to"));
  EXPECT_THAT(load_error(manifest), HasSubstr("an interrupted export"));
}
