// darkslam view: the web viewer on a finished run's folder (trajectory, keyframes, states, the
// saved map when there is one), with ground truth aligned as `darkslam eval` aligns it; served
// until Ctrl-C, or drawn once into a PNG by headless Chromium (--snapshot). The live viewer is
// `darkslam run --view` (src/view/).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <thread>

#include "command.h"
#include "common/interrupt.h"
#include "view/browser.h"
#include "view/run_folder.h"
#include "view/server.h"

namespace darkslam::app {
namespace {

struct ViewArgs {
  std::string dir;
  std::string gt;
  std::string map;
  std::string listen = "127.0.0.1:8080";
  std::string snapshot;
  std::string size = "1600x1000";
  int budget_ms = 8000;
};

// "WxH" -> width, height; an empty string when valid, else what is wrong.
std::string parse_size(const std::string& text, int* w, int* h) {
  int a = 0, b = 0;
  char x = 0, rest = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &a, &x, &b, &rest) != 3 || x != 'x' || a < 64 || b < 64 || a > 8192 ||
      b > 8192) {
    return fmt::format("--size expects WxH (64..8192 pixels each, e.g. 1600x1000), got '{}'", text);
  }
  if (w) *w = a, *h = b;
  return {};
}

int run_view(const ViewArgs& a) {
  view::RunFolderOptions o;
  o.dir = a.dir;
  o.gt = a.gt;
  o.map = a.map;
  auto state = std::make_shared<view::ViewState>();
  state->publish(view::load_run_folder(o).dump());
  if (!a.snapshot.empty()) {
    view::find_chromium();  // before the server starts: the error says what to install
    view::Server server(view::Endpoint{"127.0.0.1", 0}, state);
    view::BrowserOptions b;
    parse_size(a.size, &b.width_px, &b.height_px);  // validated by CLI11
    b.budget_ms = a.budget_ms;
    view::screenshot(server.url() + "?snapshot=1", a.snapshot, b);
    fmt::print("wrote {}\n", a.snapshot);
    return 0;
  }
  view::Endpoint e;
  view::parse_endpoint(a.listen, &e);  // validated by CLI11
  install_interrupt_handler();
  view::Server server(e, state);
  fmt::print("viewing {} at {} (Ctrl-C to stop)\n", a.dir, server.url());
  std::fflush(stdout);
  while (!interrupted()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  return 0;
}

RunFn setup(CLI::App& sub) {
  auto a = std::make_shared<ViewArgs>();
  sub.add_option("OUT_DIR", a->dir,
                 "A finished run's folder (darkslam run --out): trajectory.txt, keyframes.txt, states.txt, "
                 "summary.json; diagnostics.txt and the map saved with --save-map are drawn when present")
      ->required();
  sub.add_option("--gt", a->gt,
                 "Ground-truth trajectory (TUM, KITTI or EuRoC): aligned as `darkslam eval` aligns it (Sim(3)), "
                 "drawn, and the path coloured by each pose's error");
  sub.add_option("--map", a->map, "Saved map to draw (default: the file the run saved with --save-map, if present)");
  sub.add_option("--listen", a->listen,
                 "[HOST:]PORT to serve the page on; HOST defaults to 127.0.0.1 (this machine only), another "
                 "host is said in the log; PORT 0 takes any free port")
      ->check(CLI::Validator([](std::string& v) { return view::parse_endpoint(v, nullptr); }, "[HOST:]PORT"))
      ->capture_default_str();
  sub.add_option("--snapshot", a->snapshot,
                 "Instead of serving: draw the page once with headless Chromium (Debian package chromium) into "
                 "this PNG and exit");
  sub.add_option("--size", a->size, "Snapshot size WxH in pixels")
      ->check(CLI::Validator([](std::string& v) { return parse_size(v, nullptr, nullptr); }, "WxH"))
      ->capture_default_str();
  sub.add_option("--budget-ms", a->budget_ms, "Snapshot: how long the page may load and draw (virtual ms)")
      ->check(CLI::Range(500, 120000))
      ->capture_default_str();
  return [a] { return run_view(*a); };
}

Registration reg{"view", "Web viewer of a finished run (map, keyframes, trajectory, ground truth) or a PNG of it",
                 setup};

}  // namespace
}  // namespace darkslam::app
