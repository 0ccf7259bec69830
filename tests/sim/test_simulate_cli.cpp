// darkslam simulate end to end: agreement with the reference model of ../shared/tools, the
// layout it writes, determinism and its error handling.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/dataset.h"
#include "io/text.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using darkslam::test::run_command;

namespace {
io::DatasetOptions gray_options() {
  io::DatasetOptions o;
  o.color = io::ColorMode::Gray;
  return o;
}

std::string exe() { return test::darkslam_exe().string(); }

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every `step`-th frame from `first` on of tum_fr1_rpy as a TUM folder (images, rgb.txt, ground truth, camera).
void make_subset(const fs::path& dst, size_t first, size_t step, size_t max_frames) {
  const fs::path src = test::shared_dir() / "data" / "tum_fr1_rpy";
  fs::create_directories(dst / "rgb");
  auto dataset = io::open_dataset((src).string());
  auto& list = dynamic_cast<io::ImageListDataset&>(*dataset);
  std::string rgb = "# color images\n# timestamp filename\n";
  for (size_t i = first, n = 0; i < list.entries().size() && n < max_frames; i += step, ++n) {
    const auto& e = list.entries()[i];
    fs::copy_file(src / e.relative_path, dst / e.relative_path);
    rgb += fmt::format("{} {}\n", io::format_seconds(e.t_ns), e.relative_path.string());
  }
  test::write_file(dst / "rgb.txt", rgb);
  fs::copy_file(src / "groundtruth.txt", dst / "groundtruth.txt");
  fs::copy_file(src / "camera.yaml", dst / "camera.yaml");
}

// Every 12th frame of tum_fr1_rpy (61 frames), the input of the agreement tests. Built once
// into the build folder and shared by the tests of this file.
const fs::path& agreement_subset() {
  static const fs::path dir = [] {
    const fs::path root = test::binary_dir() / "test-data" / "sim-agreement-subset";
    if (fs::exists(root / ".complete")) return root;
    // Built under a private name and renamed, so parallel test processes never see half of it.
    const fs::path tmp = test::binary_dir() / "test-data" / fmt::format("sim-agreement-subset.tmp{}", getpid());
    fs::remove_all(tmp);
    make_subset(tmp, 0, 12, 1000);
    test::write_file(tmp / ".complete", "");
    std::error_code ec;
    fs::rename(tmp, root, ec);
    if (ec) fs::remove_all(tmp);  // another process got there first
    return root;
  }();
  return dir;
}

// Twelve consecutive frames (100..111) of tum_fr1_rpy, for the tests that need motion between
// neighbouring frames or just a short input.
const fs::path& short_sequence() {
  static const fs::path dir = [] {
    const fs::path root = test::binary_dir() / "test-data" / "sim-short";
    if (fs::exists(root / ".complete")) return root;
    const fs::path tmp = test::binary_dir() / "test-data" / fmt::format("sim-short.tmp{}", getpid());
    fs::remove_all(tmp);
    make_subset(tmp, 100, 1, 12);
    test::write_file(tmp / ".complete", "");
    std::error_code ec;
    fs::rename(tmp, root, ec);
    if (ec) fs::remove_all(tmp);
    return root;
  }();
  return dir;
}

// Mean DN over all frames of a TUM folder.
double mean_dn(const fs::path& dir) {
  auto d = io::open_dataset(dir.string(), gray_options());
  double sum = 0;
  size_t n = 0;
  while (auto f = d->next()) sum += cv::mean(f->image)[0], ++n;
  return n ? sum / static_cast<double>(n) : 0.0;
}

fs::path simulated(const std::string& name, const std::string& options, const fs::path& input) {
  const fs::path out = test::binary_dir() / "test-data" / ("sim-out-" + name);
  fs::remove_all(out);
  const auto r = run_command(fmt::format("{} simulate --dataset {} --out {} --quiet {}", exe(), input.string(),
                                         out.string(), options));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out;
}

}  // namespace

// Agreement with what make-dark-benchmark produces (its dark level, the same input frames):
// mean DN within 2%.
TEST(SimulateAgreement, DarkPresetMeanDnWithinTwoPercentOfReference) {
  DARKSLAM_REQUIRE_SHARED();
  const fs::path ours = simulated("dark", "--preset dark", agreement_subset());
  const fs::path benchmark = test::dark_benchmark_dir() / "fr1_rpy_dark";
  auto subset = io::open_dataset(agreement_subset().string());
  double sum = 0;
  size_t n = 0;
  for (const auto& e : dynamic_cast<io::ImageListDataset&>(*subset).entries()) {
    const cv::Mat img = cv::imread((benchmark / e.relative_path).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << benchmark / e.relative_path;
    sum += cv::mean(img)[0], ++n;
  }
  const double ref = sum / static_cast<double>(n);
  const double mine = mean_dn(ours);
  EXPECT_EQ(n, 61u);
  EXPECT_GT(ref, 5.0);  // the dark level is about 12 DN
  EXPECT_NEAR(mine / ref, 1.0, 0.02) << "ours " << mine << " DN, make-dark-benchmark " << ref << " DN";
  std::printf("mean DN: ours %.4f, make-dark-benchmark %.4f (ratio %.5f)\n", mine, ref, mine / ref);
}

// Photon-transfer curve: pixels grouped by their input value share one expected signal; the
// variance of their output against its mean has slope 1/K (K = 10000/255 e-/DN).
TEST(SimulateAgreement, DarkPresetPhotonTransferSlopeWithinFivePercentOfOneOverK) {
  DARKSLAM_REQUIRE_SHARED();
  const fs::path ours = simulated("dark-ptc", "--preset dark", agreement_subset());
  auto src = io::open_dataset(agreement_subset().string(), gray_options());
  auto out = io::open_dataset(ours.string(), gray_options());
  std::vector<double> sum(256, 0), sum2(256, 0), count(256, 0);
  while (auto s = src->next()) {
    auto o = out->next();
    ASSERT_TRUE(o);
    for (int y = 0; y < s->image.rows; ++y)
      for (int x = 0; x < s->image.cols; ++x) {
        const int g = s->image.at<uint8_t>(y, x);
        const double v = o->image.at<uint8_t>(y, x);
        sum[g] += v, sum2[g] += v * v, count[g] += 1;
      }
  }
  // Bins with enough pixels and a mean where quantization acts as additive noise (std > 0.5 DN).
  std::vector<double> means, variances;
  for (int g = 0; g < 256; ++g) {
    if (count[g] < 2000) continue;
    const double m = sum[g] / count[g];
    if (m < 8.0) continue;
    means.push_back(m);
    variances.push_back(sum2[g] / count[g] - m * m);
  }
  ASSERT_GE(means.size(), 30u);
  double mx = 0, my = 0;
  for (size_t i = 0; i < means.size(); ++i) mx += means[i], my += variances[i];
  mx /= means.size(), my /= means.size();
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < means.size(); ++i) {
    sxy += (means[i] - mx) * (variances[i] - my);
    sxx += (means[i] - mx) * (means[i] - mx);
  }
  const double one_over_k = 255.0 / 10000.0;
  EXPECT_NEAR(sxy / sxx, one_over_k, 0.05 * one_over_k) << "bins: " << means.size();
  std::printf("photon transfer slope %.6f DN/DN over %zu bins, 1/K = %.6f (ratio %.4f)\n", sxy / sxx, means.size(),
              one_over_k, sxy / sxx / one_over_k);
}

TEST(SimulateCli, WritesTheLayoutItReadWithTimestampsAndGroundTruth) {
  DARKSLAM_REQUIRE_SHARED();
  const fs::path out = simulated("layout", "--exposure 0.3 --gain 6 --dark-current 50 --dsnu 2 --prnu 0.01 --row-noise 2",
                                 short_sequence());
  for (const char* f : {"rgb.txt", "groundtruth.txt", "camera.yaml"}) {
    EXPECT_EQ(read_text(out / f), read_text(short_sequence() / f)) << f;
  }
  auto d = io::open_dataset(out.string());
  EXPECT_EQ(d->kind(), io::DatasetKind::Tum);
  EXPECT_EQ(d->size(), 12u);
  ASSERT_TRUE(d->ground_truth());
  const auto f = d->next();
  EXPECT_EQ(f->image.type(), CV_8UC1);
  EXPECT_EQ(f->image.size(), cv::Size(640, 480));
}

TEST(SimulateCli, SameSeedGivesIdenticalFramesAndAnotherSeedDifferent) {
  DARKSLAM_REQUIRE_SHARED();
  const fs::path a = simulated("seed-a", "--preset extreme --seed 5", short_sequence());
  const fs::path b = simulated("seed-b", "--preset extreme --seed 5", short_sequence());
  const fs::path c = simulated("seed-c", "--preset extreme --seed 6", short_sequence());
  size_t compared = 0;
  for (const auto& entry : fs::directory_iterator(a / "rgb")) {
    const auto name = entry.path().filename();
    EXPECT_EQ(read_text(entry.path()), read_text(b / "rgb" / name)) << name;
    EXPECT_NE(read_text(entry.path()), read_text(c / "rgb" / name)) << name;
    ++compared;
  }
  EXPECT_EQ(compared, 12u);
}

TEST(SimulateCli, MotionBlurFromPosesAndFromFlowSmoothTheImage) {
  DARKSLAM_REQUIRE_SHARED();
  // Noise-free comparison is not possible through the CLI, so compare gradient energy at a
  // bright exposure where shot noise is small next to the image structure.
  auto gradient_energy = [](const fs::path& dir) {
    auto d = io::open_dataset(dir.string());
    double sum = 0;
    while (auto f = d->next()) {
      cv::Mat g;
      cv::Sobel(f->image, g, CV_32F, 1, 0);
      sum += cv::norm(g, cv::NORM_L2SQR);
    }
    return sum;
  };
  const double sharp = gradient_energy(simulated("blur-none", "--exposure 0.8 --exposure-time 0.05", short_sequence()));
  const fs::path poses = simulated("blur-poses", "--exposure 0.8 --exposure-time 0.05 --motion-blur --blur-source poses", short_sequence());
  const fs::path flow = simulated("blur-flow", "--exposure 0.8 --exposure-time 0.05 --motion-blur --blur-source flow", short_sequence());
  EXPECT_LT(gradient_energy(poses), 0.8 * sharp);
  EXPECT_LT(gradient_energy(flow), 0.8 * sharp);
  // Blur moves light around but does not create or remove it.
  EXPECT_NEAR(mean_dn(poses) / mean_dn(flow), 1.0, 0.02);
}

TEST(SimulateCli, RejectsBadParametersWithClearMessages) {
  DARKSLAM_REQUIRE_SHARED();
  const std::string in = short_sequence().string();
  test::TempDir tmp;
  const std::string out = (tmp / "out").string();
  struct Case {
    std::string args;
    int exit_code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {fmt::format("--dataset {} --out {}", in, out), 2, "--preset NAME or --exposure E"},
      {fmt::format("--dataset {} --out {} --preset dark --exposure 0.1", in, out), 2, "excludes"},
      {fmt::format("--dataset {} --out {} --preset dusk", in, out), 2, "dusk"},
      {fmt::format("--dataset {} --out {} --exposure -1", in, out), 2, "--exposure"},
      {fmt::format("--dataset {} --out {} --exposure 0.1 --gain -3", in, out), 2, "--gain"},
      {fmt::format("--dataset {} --out {} --exposure 0.1 --blur-source gyro", in, out), 2, "gyro"},
      {fmt::format("--out {} --exposure 0.1", out), 2, "--dataset"},
      {fmt::format("--dataset {} --out {} --exposure 0.1", (tmp / "missing").string(), out), 1, "not found"},
      {fmt::format("--dataset {} --out {} --exposure 0.1", in, in), 1, "input dataset itself"},
  };
  for (const auto& c : cases) {
    const auto r = run_command(exe() + " simulate " + c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
}

TEST(SimulateCli, PosesBlurWithoutGroundTruthIsARuntimeError) {
  test::TempDir tmp;
  fs::create_directories(tmp / "seq" / "rgb");
  std::string rgb;
  for (int i = 0; i < 3; ++i) {
    cv::Mat img(48, 64, CV_8UC1, cv::Scalar(40 * i + 20));
    cv::imwrite((tmp / "seq" / "rgb" / fmt::format("{}.png", i)).string(), img);
    rgb += fmt::format("{}.0 rgb/{}.png\n", i, i);
  }
  test::write_file(tmp / "seq" / "rgb.txt", rgb);
  const auto r = run_command(fmt::format("{} simulate --dataset {} --out {} --exposure 0.5 --motion-blur --blur-source poses",
                                         exe(), (tmp / "seq").string(), (tmp / "out").string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("needs ground truth and intrinsics"), std::string::npos) << r.output;
  // Without poses, auto falls back to optical flow and succeeds.
  const auto ok = run_command(fmt::format("{} simulate --dataset {} --out {} --exposure 0.5 --motion-blur --quiet", exe(),
                                          (tmp / "seq").string(), (tmp / "out2").string()));
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("motion blur flow"), std::string::npos) << ok.output;
}
