#pragma once
// The live view's HTTP side (cpp-httplib, on 127.0.0.1): the page (supervisor/view/), the plot
// library from Debian's libjs-dygraphs, the store's state as JSON, and the run's verbs. Knows no
// transport: the verbs are callbacks (hil-view's do what hil swap, hil inject and a stop do); a
// replay serves without them.
//   GET  /                  index.html, view.js, view.css
//   GET  /dygraphs/...      dygraph.min.js, dygraph.min.css
//   GET  /api/state?since=N the store's state, with the plot rows from id N on
//   POST /api/swap          {"to": NAME}
//   POST /api/inject        {"force": [FX, FY, FZ], "torque": [MX, MY, MZ], "duration": S}
//   POST /api/stop
// A verb answers {"ok": bool, "message": TEXT}; without verbs, 403.

#include "hil/supervisor/live_view.hpp"

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

namespace httplib {
class Server;
}

namespace hil::supervisor {

struct VerbResult {
  bool ok = false;
  std::string message;
};

struct ViewVerbs {
  std::function<VerbResult(const std::string& to)> swap;
  std::function<VerbResult(const std::array<double, 3>& force, const std::array<double, 3>& torque, double duration_s)>
      inject;
  std::function<VerbResult()> stop;
};

struct LiveViewServerOptions {
  std::string host = "127.0.0.1";
  int port = 8640;          // 0: a free one
  std::string assets_dir;   // index.html, view.js, view.css
  std::string dygraphs_dir = "/usr/share/javascript/dygraphs";
  std::optional<ViewVerbs> verbs;  // none: the page shows no buttons (a replay)
  std::string mode = "live";       // shown on the page: "live", "replay"
};

class LiveViewServer {
 public:
  LiveViewServer(LiveStore& store, LiveViewServerOptions options);
  ~LiveViewServer();  // stops serving
  LiveViewServer(const LiveViewServer&) = delete;
  LiveViewServer& operator=(const LiveViewServer&) = delete;

  // Binds and serves on a thread of its own; returns the port. Throws std::runtime_error naming
  // the address when it cannot bind or a folder is missing.
  int start();
  void stop();
  [[nodiscard]] std::string url() const;

 private:
  LiveStore& store_;
  LiveViewServerOptions options_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = -1;
};

}  // namespace hil::supervisor
