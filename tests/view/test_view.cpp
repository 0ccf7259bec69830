// The viewer without a browser: the run folder as state, the endpoint syntax, and the CLI's
// bad input (port in use, missing or malformed files) exiting 1 with the reason.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "synthetic_run.h"
#include "view/run_folder.h"
#include "view/server.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

std::string exe() { return test::darkslam_exe().string(); }

// A listening socket on 127.0.0.1, any free port; closed with the object.
class PortHolder {
 public:
  PortHolder() {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd_, 1) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      ADD_FAILURE() << "cannot hold a port";
    }
    port_ = ntohs(a.sin_port);
  }
  ~PortHolder() { ::close(fd_); }
  int port() const { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
};

}  // namespace

TEST(View, ParsesHostAndPort) {
  view::Endpoint e;
  EXPECT_EQ(view::parse_endpoint("8080", &e), "");
  EXPECT_EQ(e.host, "127.0.0.1");
  EXPECT_EQ(e.port, 8080);
  EXPECT_EQ(view::parse_endpoint("0.0.0.0:0", &e), "");
  EXPECT_EQ(e.host, "0.0.0.0");
  EXPECT_EQ(e.port, 0);
  EXPECT_EQ(view::parse_endpoint("[::1]:9000", &e), "");
  EXPECT_EQ(e.host, "::1");
  for (const char* bad : {"", "http", "70000", "-1", ":80", "host:", "12ab"}) {
    EXPECT_NE(view::parse_endpoint(bad, nullptr).find("[HOST:]PORT"), std::string::npos) << bad;
  }
}

TEST(View, RunFolderBecomesTheStateThePageDraws) {
  test::TempDir dir;
  const auto run = test::write_synthetic_run(dir.path());
  const nlohmann::json j = view::load_run_folder({run.dir, "", {}});
  EXPECT_EQ(j["mode"], "finished");
  EXPECT_EQ(j["frames"], test::SyntheticRun::kFrames);
  const size_t poses = test::SyntheticRun::kFrames - test::SyntheticRun::kUninitialized;
  EXPECT_EQ(j["trajectory"]["xyz"].size(), 3 * poses);
  EXPECT_EQ(j["keyframes"]["pose"].size(), 7u * test::SyntheticRun::kKeyframes);
  EXPECT_EQ(j["series"]["state"].size(), static_cast<size_t>(test::SyntheticRun::kFrames));
  EXPECT_EQ(j["series"]["light"]["exposure_dn"].size(), static_cast<size_t>(test::SyntheticRun::kFrames));
  EXPECT_FALSE(j.contains("points")) << "no saved map";
  EXPECT_FALSE(j.contains("gt"));
}

TEST(View, GroundTruthIsAlignedIntoTheRunsWorldAsEvalAlignsIt) {
  test::TempDir dir;
  const auto run = test::write_synthetic_run(dir.path());
  const nlohmann::json j = view::load_run_folder({run.dir, run.gt.string(), {}});
  const size_t poses = test::SyntheticRun::kFrames - test::SyntheticRun::kUninitialized;
  ASSERT_EQ(j["trajectory"]["error_m"].size(), poses);
  EXPECT_NEAR(j["eval"]["scale"].get<double>(), 2.0, 0.01) << "ground truth is the path scaled by 2";
  // The path is the ground truth up to the similarity and a slow drift in height: small errors,
  // and the aligned ground truth lies on the path in the run's world.
  double worst = 0;
  for (const auto& e : j["trajectory"]["error_m"]) worst = std::max(worst, e.get<double>());
  EXPECT_LT(worst, 0.2);
  const auto& gt = j["gt"]["xyz"];
  const auto& est = j["trajectory"]["xyz"];
  ASSERT_EQ(gt.size(), 3u * test::SyntheticRun::kFrames);
  const size_t k = 3 * test::SyntheticRun::kUninitialized;  // the first estimated pose's ground truth
  EXPECT_NEAR(gt[k].get<double>(), est[0].get<double>(), 0.1);
  EXPECT_NEAR(gt[k + 2].get<double>(), est[2].get<double>(), 0.1);
}

TEST(View, BadRunFoldersExitOneNamingTheFile) {
  test::TempDir dir;
  auto r = test::run_command(exe() + " view " + (dir / "nothing").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("run folder not found: " + (dir / "nothing").string()), std::string::npos) << r.output;

  test::write_file(dir / "file.txt", "x");
  r = test::run_command(exe() + " view " + (dir / "file.txt").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is not a folder"), std::string::npos) << r.output;

  fs::create_directories(dir / "empty");
  r = test::run_command(exe() + " view " + (dir / "empty").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find((dir / "empty" / "trajectory.txt").string() + " not found"), std::string::npos) << r.output;

  const auto run = test::write_synthetic_run(dir / "bad");
  test::write_file(run.dir / "trajectory.txt", test::tum_line(1, 0, 0, 0) + "2.0 0 0 zero 0 0 0 1\n");
  r = test::run_command(exe() + " view " + run.dir.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("trajectory.txt:2"), std::string::npos) << r.output;

  const auto run2 = test::write_synthetic_run(dir / "bad2");
  test::write_file(run2.dir / "diagnostics.txt", "1.0 OK 3 4\n");
  r = test::run_command(exe() + " view " + run2.dir.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("diagnostics.txt:1: expected 8 fields"), std::string::npos) << r.output;

  const auto run3 = test::write_synthetic_run(dir / "bad3");
  test::write_file(run3.dir / "notamap.dsm", "hello");
  r = test::run_command(exe() + " view " + run3.dir.string() + " --map " + (run3.dir / "notamap.dsm").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("not a DarkSLAM map"), std::string::npos) << r.output;
}

TEST(View, PortInUseExitsOne) {
  test::TempDir dir;
  const auto run = test::write_synthetic_run(dir.path());
  PortHolder held;
  const std::string port = std::to_string(held.port());
  auto r = test::run_command(exe() + " view " + run.dir.string() + " --listen 127.0.0.1:" + port);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("port " + port + " is in use"), std::string::npos) << r.output;
  // darkslam run binds before it reads the dataset: the same error at once.
  r = test::run_command(exe() + " run --dataset " + (dir / "no-dataset").string() + " --out " +
                        (dir / "out").string() + " --view " + port);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("port " + port + " is in use"), std::string::npos) << r.output;
  r = test::run_command(exe() + " run --dataset x --out y --view 99999");
  EXPECT_EQ(r.exit_code, 2) << r.output;  // a usage error, as every option's
  EXPECT_NE(r.output.find("[HOST:]PORT"), std::string::npos) << r.output;
}
