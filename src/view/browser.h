// Headless Chromium (Debian package chromium) on a viewer page: a PNG of it (`darkslam view
// --snapshot`) and the DOM after its scripts ran (the browser tests read the page's summary,
// <pre id="viewer-summary">, from it). WebGL runs on SwiftShader, so no GPU or display is needed.
// Each call uses a profile folder of its own, so that several may run at once.
#pragma once

#include <filesystem>
#include <string>

namespace darkslam::view {

// The chromium executable on PATH (chromium, chromium-browser, google-chrome); Error saying
// which package to install when there is none.
std::filesystem::path find_chromium();

struct BrowserOptions {
  int width_px = 1280, height_px = 800;
  // How long the page may run before the picture or the DOM is taken (--virtual-time-budget:
  // virtual time, which stands still while a request is open, so a live page must stop its
  // event stream first: the page's ?updates=N).
  int budget_ms = 5000;
};

// Writes `png` (temporary name, then rename). Error when chromium fails or writes no PNG.
void screenshot(const std::string& url, const std::filesystem::path& png, const BrowserOptions& options);
// The page's DOM as text. Error when chromium fails.
std::string dump_dom(const std::string& url, const BrowserOptions& options);

}  // namespace darkslam::view
