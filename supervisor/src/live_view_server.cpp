#include "hil/supervisor/live_view_server.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <stdexcept>

namespace hil::supervisor {

namespace {
using json = nlohmann::json;
namespace fs = std::filesystem;

void reply(httplib::Response& res, const json& body, int status = 200) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body.dump(), "application/json");
}

void verb_reply(httplib::Response& res, const VerbResult& r) {
  reply(res, {{"ok", r.ok}, {"message", r.message}}, r.ok ? 200 : 409);
}
}  // namespace

LiveViewServer::LiveViewServer(LiveStore& store, LiveViewServerOptions options)
    : store_(store), options_(std::move(options)), server_(std::make_unique<httplib::Server>()) {}

LiveViewServer::~LiveViewServer() { stop(); }

int LiveViewServer::start() {
  for (const auto* dir : {&options_.assets_dir, &options_.dygraphs_dir}) {
    if (!fs::exists(fs::path(*dir))) throw std::runtime_error("live view: no folder " + *dir);
  }
  auto& svr = *server_;
  // A swap or a stop waits up to 15 s for its answer while the page keeps polling: more
  // threads than the browser's connections (6) plus the verbs.
  svr.new_task_queue = [] { return new httplib::ThreadPool(16); };
  // Headers and body go out in separate writes: with Nagle's algorithm and the browser's delayed
  // ACK each poll waited 40 ms (measured: fetch 40-80 ms in Chromium, 2 ms with curl).
  svr.set_tcp_nodelay(true);
  svr.set_mount_point("/dygraphs", options_.dygraphs_dir);
  svr.set_mount_point("/", options_.assets_dir);
  svr.Get("/api/state", [this](const httplib::Request& req, httplib::Response& res) {
    std::uint64_t since = 0;
    if (req.has_param("since")) {
      try {
        since = std::stoull(req.get_param_value("since"));
      } catch (const std::exception&) {
        return reply(res, {{"error", "since: not a number"}}, 400);
      }
    }
    json s = store_.state(since);
    s["mode"] = options_.mode;
    s["verbs"] = options_.verbs.has_value();
    reply(res, s);
  });
  // A page of another site in the same browser may POST to 127.0.0.1 too, but cannot add a
  // header of its own without a CORS preflight, which this server never grants: the verbs take
  // only requests that carry X-HIL-View, as the view's page sends them.
  const auto verbs_or_403 = [this](const httplib::Request& req, httplib::Response& res) -> const ViewVerbs* {
    if (!req.has_header("X-HIL-View")) {
      reply(res, {{"ok", false}, {"message", "the run's verbs answer the view's own page only (header X-HIL-View)"}}, 403);
      return nullptr;
    }
    if (options_.verbs) return &*options_.verbs;
    reply(res, {{"ok", false}, {"message", "this view is read-only (" + options_.mode + ")"}}, 403);
    return nullptr;
  };
  const auto body = [](const httplib::Request& req) {
    return req.body.empty() ? json::object() : json::parse(req.body);
  };
  svr.Post("/api/swap", [=, this](const httplib::Request& req, httplib::Response& res) {
    const ViewVerbs* v = verbs_or_403(req, res);
    if (v == nullptr) return;
    try {
      const std::string to = body(req).at("to").get<std::string>();
      store_.note("view: swap to " + to + " requested");
      const VerbResult r = v->swap(to);
      store_.note("view: swap to " + to + ": " + r.message);
      verb_reply(res, r);
    } catch (const json::exception& e) {
      reply(res, {{"ok", false}, {"message", std::string("expected {\"to\": NAME}: ") + e.what()}}, 400);
    }
  });
  svr.Post("/api/inject", [=, this](const httplib::Request& req, httplib::Response& res) {
    const ViewVerbs* v = verbs_or_403(req, res);
    if (v == nullptr) return;
    try {
      const json b = body(req);
      const auto force = b.at("force").get<std::array<double, 3>>();
      const auto torque = b.value("torque", std::array<double, 3>{0, 0, 0});
      const double duration = b.at("duration").get<double>();
      if (!(duration > 0) || !std::isfinite(duration)) {
        return reply(res, {{"ok", false}, {"message", "duration: expected simulated seconds > 0"}}, 400);
      }
      for (const double x : force) {
        if (!std::isfinite(x)) return reply(res, {{"ok", false}, {"message", "force: expected numbers"}}, 400);
      }
      const VerbResult r = v->inject(force, torque, duration);
      store_.note("view: inject: " + r.message);
      verb_reply(res, r);
    } catch (const json::exception& e) {
      reply(res, {{"ok", false}, {"message", std::string("expected {\"force\": [3], \"duration\": S}: ") + e.what()}},
            400);
    }
  });
  svr.Post("/api/stop", [=, this](const httplib::Request& req, httplib::Response& res) {
    const ViewVerbs* v = verbs_or_403(req, res);
    if (v == nullptr) return;
    store_.note("view: stop requested");
    const VerbResult r = v->stop();
    store_.note("view: stop: " + r.message);
    verb_reply(res, r);
  });
  const int port = options_.port == 0 ? svr.bind_to_any_port(options_.host) : options_.port;
  if (port < 0 || (options_.port != 0 && !svr.bind_to_port(options_.host, options_.port))) {
    throw std::runtime_error("live view: cannot listen on " + options_.host + ":" + std::to_string(options_.port) +
                             " (in use? --port 0 takes a free one)");
  }
  port_ = port;
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  return port_;
}

void LiveViewServer::stop() {
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string LiveViewServer::url() const { return "http://" + options_.host + ":" + std::to_string(port_) + "/"; }

}  // namespace hil::supervisor
