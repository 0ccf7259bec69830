// The learned enhancers and the ONNX path against the PyTorch / OpenCV reference outputs in
// ../shared/oracle/enhancers (index.json lists the cases) and ../shared/models/test.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>

#include "enhance/enhancer.h"
#include "enhance/learned.h"
#include "enhance/nn.h"
#include "enhance/weights.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using namespace darkslam::enhance;

namespace {

fs::path oracle_dir() { return test::shared_dir() / "oracle" / "enhancers"; }
fs::path models_dir() { return test::shared_dir() / "models"; }

// The spec and weight file of an oracle model name.
struct ModelRef {
  std::string spec;
  std::string weights;
  int scale = 0;  // zerodcepp
};

ModelRef model_ref(const std::string& model) {
  if (model == "zerodce") return {"zerodce", "zerodce"};
  if (model == "zerodcepp_sf12") return {"zerodcepp:scale=12", "zerodcepp", 12};
  if (model == "zerodcepp_sf1") return {"zerodcepp:scale=1", "zerodcepp", 1};
  if (model.rfind("sci_", 0) == 0) return {"sci:" + model.substr(4), model};
  ADD_FAILURE() << "unknown oracle model " << model;
  return {};
}

std::unique_ptr<LearnedModel> load_model(const std::string& model) {
  const ModelRef ref = model_ref(model);
  const WeightFile w = load_model_weights(models_dir(), ref.weights);
  if (model == "zerodce") return make_zerodce(w);
  if (ref.scale) return make_zerodcepp(w, ref.scale);
  return make_sci(w, model.substr(4));
}

// 8-bit agreement: within 1 level on at least 99.9% of the values and never more than 2 off.
void expect_close_u8(const cv::Mat& ours, const cv::Mat& reference, const std::string& what) {
  ASSERT_EQ(ours.size(), reference.size()) << what;
  ASSERT_EQ(ours.type(), reference.type()) << what;
  cv::Mat diff;
  cv::absdiff(ours, reference, diff);
  diff = diff.reshape(1);
  const double worst = cv::norm(diff, cv::NORM_INF);
  const double within_one = static_cast<double>(cv::countNonZero(diff <= 1)) / static_cast<double>(diff.total());
  EXPECT_LE(worst, 2) << what;
  EXPECT_GE(within_one, 0.999) << what;
}

// Every case of one model in index.json.
void check_model(const std::string& model) {
  std::ifstream f(oracle_dir() / "index.json");
  ASSERT_TRUE(f) << "cannot read " << (oracle_dir() / "index.json");
  const auto index = nlohmann::json::parse(f);
  const ModelRef ref = model_ref(model);
  const auto enhancer = make_enhancer(ref.spec, EnhancerOptions{models_dir()});
  auto float_model = load_model(model);
  int cases = 0;
  for (const auto& c : index.at("cases")) {
    if (c.at("model") != model) continue;
    ++cases;
    const std::string input_name = c.at("input");
    SCOPED_TRACE(model + " on " + input_name);
    cv::Mat in = cv::imread((oracle_dir() / input_name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(in.empty());
    const int h = c.at("model_input_hw")[0], w = c.at("model_input_hw")[1];
    in = in(cv::Rect(0, 0, w, h)).clone();  // the reference crops top-left (Zero-DCE++ at scale 12)

    EnhanceOutput out;
    enhancer->apply(in, out);
    const cv::Mat ref8 = cv::imread((oracle_dir() / c.at("png8").get<std::string>()).string(), cv::IMREAD_COLOR);
    expect_close_u8(out.color, ref8, "colour");
    if (c.contains("gray8")) {
      const cv::Mat gray8 = cv::imread((oracle_dir() / c.at("gray8").get<std::string>()).string(), cv::IMREAD_UNCHANGED);
      expect_close_u8(out.gray, gray8, "gray");
    }
    if (c.contains("f32")) {
      cv::Mat rgb;
      float_model->run(in, OutputRows{nullptr, &rgb});
      std::ifstream bin(oracle_dir() / c.at("f32").get<std::string>(), std::ios::binary);
      cv::Mat expected(h, w, CV_32FC3);
      bin.read(reinterpret_cast<char*>(expected.data), static_cast<std::streamsize>(expected.total() * 3 * sizeof(float)));
      ASSERT_TRUE(bin) << "short reference " << c.at("f32");
      EXPECT_LE(cv::norm(rgb, expected, cv::NORM_INF), 1e-4) << "float32 crop";
    }
  }
  EXPECT_GT(cases, 0) << "no cases for " << model << " in index.json";
}

}  // namespace

TEST(LearnedOracle, ZeroDce) {
  DARKSLAM_REQUIRE_SHARED();
  check_model("zerodce");
}

TEST(LearnedOracle, ZeroDcePPScale12) {
  DARKSLAM_REQUIRE_SHARED();
  check_model("zerodcepp_sf12");
}

TEST(LearnedOracle, ZeroDcePPScale1) {
  DARKSLAM_REQUIRE_SHARED();
  check_model("zerodcepp_sf1");
}

TEST(LearnedOracle, SciEasy) {
  DARKSLAM_REQUIRE_SHARED();
  check_model("sci_easy");
}

TEST(LearnedOracle, SciMedium) {
  DARKSLAM_REQUIRE_SHARED();
  check_model("sci_medium");
}

TEST(LearnedOracle, SciDifficult) {
  DARKSLAM_REQUIRE_SHARED();
  check_model("sci_difficult");
}

// Every model case of index.json is covered by one of the tests above.
TEST(LearnedOracle, IndexHasNoOtherModels) {
  DARKSLAM_REQUIRE_SHARED();
  std::ifstream f(oracle_dir() / "index.json");
  const auto index = nlohmann::json::parse(f);
  const std::vector<std::string> known{"zerodce", "zerodcepp_sf12", "zerodcepp_sf1", "sci_easy", "sci_medium", "sci_difficult"};
  for (const auto& c : index.at("cases")) {
    EXPECT_NE(std::find(known.begin(), known.end(), c.at("model").get<std::string>()), known.end()) << c.at("model");
  }
}

// The float crops with each kernel set this CPU can run (CI machines may differ from ours).
TEST(LearnedOracle, FloatCropsWithEveryKernelSet) {
  DARKSLAM_REQUIRE_SHARED();
  const std::string best = nn::kernel_isa();
  std::vector<std::string> isas{"baseline"};
  if (best != "baseline") isas.push_back("avx2");
  if (best == "avx512") isas.push_back("avx512");
  const cv::Mat in = cv::imread((oracle_dir() / "inputs" / "DICM_02_crop64x48.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(in.empty());
  for (const std::string& isa : isas) {
    nn::force_kernel_isa(isa);
    for (const std::string model : {"zerodce", "zerodcepp_sf1", "sci_difficult"}) {
      SCOPED_TRACE(isa + " " + model);
      cv::Mat rgb;
      load_model(model)->run(in, OutputRows{nullptr, &rgb});
      std::ifstream bin(oracle_dir() / model / "DICM_02_crop64x48.f32.bin", std::ios::binary);
      cv::Mat expected(in.rows, in.cols, CV_32FC3);
      bin.read(reinterpret_cast<char*>(expected.data), static_cast<std::streamsize>(expected.total() * 3 * sizeof(float)));
      ASSERT_TRUE(bin);
      EXPECT_LE(cv::norm(rgb, expected, cv::NORM_INF), 1e-4);
    }
  }
  nn::force_kernel_isa(best);
}

TEST(OnnxEnhancer, EnlightenGanPresetMatchesTheReference) {
  DARKSLAM_REQUIRE_SHARED();
  const fs::path dir = models_dir() / "test";
  const auto e = make_enhancer("onnx:" + (dir / "egan_like_w4.onnx").string() + ",preset=enlightengan");
  const cv::Mat in = cv::imread((oracle_dir() / "inputs" / "DICM_02_640x480.png").string(), cv::IMREAD_COLOR);
  EnhanceOutput out;
  e->apply(in, out);
  const cv::Mat ref = cv::imread((dir / "egan_like_w4.DICM_02_640x480.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(ref.empty());
  ASSERT_EQ(out.color.size(), ref.size());
  EXPECT_LE(cv::norm(out.color, ref, cv::NORM_INF), 1);
  cv::Mat gray;
  cv::cvtColor(out.color, gray, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(out.gray, gray, cv::NORM_INF), 0);
  EXPECT_NE(e->spec().find("pad=plus,pad_to=16"), std::string::npos) << e->spec();
}
