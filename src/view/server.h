// The viewer's HTTP server (cpp-httplib, Debian libcpp-httplib-dev) on its own threads:
//   /                 the page (data/viewer/, found like the other shipped files)
//   /three/...        three.js from Debian's libjs-three (/usr/share/javascript/three)
//   /state.json       the whole state (ViewState)
//   /events           server-sent events: the state again each time it changes
//   /frame/raw.jpg, /frame/enhanced.jpg   the current frame's images (404 when none)
// Listens on 127.0.0.1 unless another host is asked for (then it says so in the log).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "view/view_state.h"

namespace httplib {
class Server;
}

namespace darkslam::view {

struct Endpoint {
  std::string host = "127.0.0.1";
  int port = 0;  // 0: any free port (the log and port() say which)
};

// "[HOST:]PORT" (PORT 0..65535; an IPv6 host in brackets, [::1]:8080). An empty string when
// valid, else what is wrong (the CLI's validator); `out` set when valid and not null.
std::string parse_endpoint(const std::string& text, Endpoint* out);

// The folder of the page (data/viewer) and of three.js; Error saying what to install when one
// is missing.
std::filesystem::path page_dir();
std::filesystem::path three_dir();

class Server {
 public:
  // Binds at once: Error "port N is in use" (or why else it cannot listen), so that a run does
  // not start for a viewer that cannot be reached.
  Server(const Endpoint& endpoint, std::shared_ptr<ViewState> state);
  ~Server();  // closes the event streams and stops
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const { return port_; }
  std::string url() const;

 private:
  void add_routes();
  std::shared_ptr<ViewState> state_;
  std::unique_ptr<httplib::Server> http_;
  std::string host_;
  int port_ = 0;
  std::thread thread_;
};

}  // namespace darkslam::view
