#include "view/server.h"

#include <fmt/format.h>
#include <httplib.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstring>

#include "common/data_files.h"
#include "common/error.h"
#include "view/background_thread.h"

namespace fs = std::filesystem;

namespace darkslam::view {
namespace {

constexpr const char* kThreeDir = "/usr/share/javascript/three";
constexpr auto kStreamWait = std::chrono::milliseconds(1000);  // a keep-alive comment at least this often

bool is_loopback(const std::string& host) { return host == "127.0.0.1" || host == "localhost" || host == "::1"; }

// One server-sent event: the JSON is a single line, so one data field carries it.
std::string event(const Published& p) { return fmt::format("id: {}\nevent: state\ndata: {}\n\n", p.version, *p.json); }

void send_image(const Bytes& jpeg, httplib::Response& res) {
  if (!jpeg) {
    res.status = 404;
    res.set_content("no frame yet\n", "text/plain");
    return;
  }
  res.set_header("Cache-Control", "no-store");
  res.set_content(jpeg->data(), jpeg->size(), "image/jpeg");
}

}  // namespace

std::string parse_endpoint(const std::string& text, Endpoint* out) {
  Endpoint e;
  std::string port = text;
  const size_t colon = text.rfind(':');
  if (colon != std::string::npos) {
    e.host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (e.host.size() > 2 && e.host.front() == '[' && e.host.back() == ']') e.host = e.host.substr(1, e.host.size() - 2);
    if (e.host.empty()) return fmt::format("expected [HOST:]PORT, got '{}' (empty host)", text);
  }
  char* end = nullptr;
  errno = 0;
  const long p = port.empty() ? -1 : std::strtol(port.c_str(), &end, 10);
  if (port.empty() || errno != 0 || *end != '\0' || p < 0 || p > 65535) {
    return fmt::format("expected [HOST:]PORT with PORT 0..65535 (0: any free port), got '{}'", text);
  }
  e.port = static_cast<int>(p);
  if (out) *out = e;
  return {};
}

fs::path page_dir() {
  const fs::path index = find_shipped_file("viewer", "index.html", DARKSLAM_INSTALL_VIEWER_DIR);
  if (index.empty()) {
    fail("the viewer's page (data/viewer/index.html) was found neither beside the darkslam binary nor in {}: "
         "reinstall darkslam",
         DARKSLAM_INSTALL_VIEWER_DIR);
  }
  return index.parent_path();
}

fs::path three_dir() {
  const fs::path dir = kThreeDir;
  std::error_code ec;
  for (const char* file : {"build/three.min.js", "examples/js/controls/OrbitControls.js"}) {
    if (!fs::is_regular_file(dir / file, ec)) {
      fail("three.js not found ({} is missing): install the Debian package libjs-three (scripts/install-deps)",
           (dir / file).string());
    }
  }
  return dir;
}

Server::Server(const Endpoint& endpoint, std::shared_ptr<ViewState> state)
    : state_(std::move(state)), http_(std::make_unique<httplib::Server>()), host_(endpoint.host) {
  const fs::path page = page_dir(), three = three_dir();
  if (!http_->set_mount_point("/three", three.string()) || !http_->set_mount_point("/", page.string())) {
    fail("viewer: cannot serve the folders {} and {}", page.string(), three.string());
  }
  add_routes();
  errno = 0;
  if (endpoint.port == 0) {
    port_ = http_->bind_to_any_port(host_);
    if (port_ < 0) port_ = 0;
  } else if (http_->bind_to_port(host_, endpoint.port)) {
    port_ = endpoint.port;
  }
  if (port_ == 0) {
    if (errno == EADDRINUSE) {
      fail("viewer: port {} is in use on {} (pick another, or 0 for any free port)", endpoint.port, host_);
    }
    fail("viewer: cannot listen on {}:{} ({}; the host must be an address of this machine)", host_, endpoint.port,
         errno ? std::strerror(errno) : "bind failed");
  }
  thread_ = std::thread([this] {
    run_in_background();
    http_->listen_after_bind();
  });
  if (is_loopback(host_)) {
    spdlog::info("viewer: {} (this machine only; give HOST:PORT to listen for others)", url());
  } else {
    spdlog::warn("viewer: listening on {}:{}, reachable from other machines: {}", host_, port_, url());
  }
}

Server::~Server() {
  state_->close();
  http_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string Server::url() const {
  const bool v6 = host_.find(':') != std::string::npos;
  return fmt::format("http://{}{}{}:{}/", v6 ? "[" : "", host_, v6 ? "]" : "", port_);
}

void Server::add_routes() {
  // Every request runs behind SLAM (the pool's threads are httplib's: lowered on their first).
  http_->set_pre_routing_handler([](const httplib::Request&, httplib::Response&) {
    run_in_background();
    return httplib::Server::HandlerResponse::Unhandled;
  });
  auto state = state_;
  http_->Get("/state.json", [state](const httplib::Request&, httplib::Response& res) {
    state->requested();
    res.set_header("Cache-Control", "no-store");
    res.set_content(*state->current().json, "application/json");
  });
  http_->Get("/frame/raw.jpg", [state](const httplib::Request&, httplib::Response& res) {
    send_image(state->current().raw_jpeg, res);
  });
  http_->Get("/frame/enhanced.jpg", [state](const httplib::Request&, httplib::Response& res) {
    send_image(state->current().enhanced_jpeg, res);
  });
  http_->Get("/events", [state](const httplib::Request&, httplib::Response& res) {
    state->stream_opened();
    res.set_header("Cache-Control", "no-store");
    auto seen = std::make_shared<uint64_t>(0);
    res.set_chunked_content_provider(
        "text/event-stream",
        [state, seen](size_t, httplib::DataSink& sink) {
          if (state->closed() || !sink.is_writable()) return false;
          const Published p = state->wait_newer(*seen, kStreamWait);
          if (state->closed()) return false;
          const std::string text = p.version > *seen ? event(p) : std::string(": keep-alive\n\n");
          *seen = p.version;
          return sink.write(text.data(), text.size());
        },
        [state](bool) { state->stream_closed(); });
  });
}

}  // namespace darkslam::view
