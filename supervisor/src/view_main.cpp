// hil-view: the live view of a run. Joins the run's DDS domain as a plain participant (no
// status of its own: the supervisor does not count it among the run's nodes), feeds what it
// takes to a LiveStore, and serves the page on 127.0.0.1 (`hil view`, `hil run --view`).
// Once summary.json appears in the run's results folder it shows it and takes nothing more
// from the domain: the run's final state stays on the page as long as this process lives.

#include "hil/dds/node.hpp"
#include "hil/dds/run_protocol.hpp"
#include "hil/supervisor/live_view.hpp"
#include "hil/supervisor/live_view_server.hpp"
#include "hil/supervisor/run_tools.hpp"
#include "hil/supervisor/scenario.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

namespace {

using namespace hil;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

// The run's summary.json once it is whole (the supervisor may be writing it as we look).
std::optional<nlohmann::json> read_summary(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-view: the live view of a HIL run in the browser (http://127.0.0.1:PORT/)"};
  dds::NodeOptions node;
  dds::add_node_options(app, node, "hil-view");
  std::string scenario_path, results;
  int port = 8640;
  bool read_only = false;
  std::string assets = HIL_VIEW_ASSETS, dygraphs = "/usr/share/javascript/dygraphs";
  app.add_option("--scenario", scenario_path, "the run's scenario (robot, controllers, duration)")->required();
  app.add_option("--results", results, "the run's results folder, where summary.json appears");
  app.add_option("--port", port, "HTTP port on 127.0.0.1 (0: a free one)")->check(CLI::Range(0, 65535))->capture_default_str();
  app.add_flag("--read-only", read_only, "no buttons: the page only watches");
  app.add_option("--assets", assets, "folder of index.html, view.js, view.css")->capture_default_str();
  app.add_option("--dygraphs", dygraphs, "folder of dygraph.min.js (Debian's libjs-dygraphs)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  dds::setup_logging(node);
  dds::install_stop_handlers();

  supervisor::Scenario scenario;
  try {
    scenario = supervisor::load_scenario(scenario_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-view: %s\n", e.what());
    return dds::exit_bad_input;
  }
  const std::string run_name = results.empty() ? scenario.name : fs::path(results).filename().string();
  supervisor::LiveStore store(supervisor::live_view_config(scenario, run_name, node.run_id));

  std::unique_ptr<dds::Participant> participant;
  try {
    participant = dds::Participant::create(dds::parse_vendor(node.vendor), {node.domain_id, node.name});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-view: %s\n", e.what());
    return dds::exit_failed;
  }
  auto& p = *participant;
  auto truth_reader = p.create_reader(dds::topics::plant_truth, dds::profiles::plant_truth());
  auto chunk_reader = p.create_reader(dds::topics::trajectory, dds::profiles::trajectory());
  auto status_reader = p.create_reader(dds::topics::node_status, dds::profiles::node_status());
  // As the supervisor's: no deadline and a lease no writer exceeds, so it is compatible with
  // every controller's offer; only the plant counts deadlines and liveliness.
  dds::LoopTiming timing;
  timing.deadline_slack = std::chrono::seconds(3600);
  timing.liveliness_lease = std::chrono::seconds(3600);
  auto command_reader = p.create_reader(dds::topics::torque_command, dds::profiles::torque_command(timing));
  std::unique_ptr<dds::Reader<wire::ContactWrench>> wrench_reader;

  const supervisor::ToolTarget target{node.domain_id, "run " + run_name + " (domain " + std::to_string(node.domain_id) + ")"};
  supervisor::LiveViewServerOptions so;
  so.port = port;
  so.assets_dir = assets;
  so.dygraphs_dir = dygraphs;
  const auto as_verb = [](const supervisor::ToolResult& r) { return supervisor::VerbResult{r.status == 0, r.message}; };
  if (!read_only) {
    supervisor::ViewVerbs v;
    // What `hil swap --to NAME`, `hil inject` and a stop do, on this participant.
    v.swap = [&, as_verb](const std::string& to) {
      return as_verb(supervisor::send_request(p, target, supervisor::supervisor_request(wire::RunCommandKind::swap, to, 0.0, 0.0)));
    };
    v.inject = [&, as_verb](const std::array<double, 3>& f, const std::array<double, 3>& m, double d) {
      return as_verb(supervisor::inject_wrench(p, target, f, m, d));
    };
    v.stop = [&, as_verb] { return as_verb(supervisor::stop_run(p, target)); };
    so.verbs = v;
  }
  supervisor::LiveViewServer server(store, so);
  try {
    server.start();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-view: %s\n", e.what());
    return dds::exit_bad_input;
  }
  std::printf("live view: %s\n", server.url().c_str());
  std::fflush(stdout);

  // The plant's records are reliable and kept whole: a reader that falls behind holds the plant
  // back. This thread does nothing but take and store.
  std::atomic<bool> feeding{true};
  std::thread feeder([&] {
    std::uint64_t truths = 0;
    while (feeding && !dds::stop_requested()) {
      bool any = false;
      wire::PlantTruth t;
      while (truth_reader->take(t)) {
        store.add_truth(t);
        any = true;
        ++truths;
      }
      wire::TrajectoryChunk c;
      while (chunk_reader->take(c)) store.add_chunk(c);
      wire::NodeStatus s;
      while (status_reader->take(s)) store.add_status(s);
      wire::TorqueCommand tc;
      while (command_reader->take(tc)) store.add_command(tc);
      // Contact wrenches only once the plant steps: before then the supervisor counts the
      // readers of its wrench writer to know the plant's is there (supervisor_node.cpp).
      if (!wrench_reader && truths > 0) {
        wrench_reader = p.create_reader(dds::topics::contact_wrench, dds::profiles::contact_wrench());
      }
      if (wrench_reader) {
        wire::ContactWrench w;
        while (wrench_reader->take(w)) store.add_wrench(w);
      }
      if (!any) truth_reader->wait(20ms);
    }
  });

  const fs::path summary_file = results.empty() ? fs::path() : fs::path(results) / "summary.json";
  // A summary.json there before this view started is an earlier run's in the same folder.
  std::error_code ec;
  std::optional<fs::file_time_type> stale;
  if (!summary_file.empty() && fs::exists(summary_file)) stale = fs::last_write_time(summary_file, ec);
  while (!dds::stop_requested()) {
    std::this_thread::sleep_for(200ms);
    if (summary_file.empty() || store.has_summary() || !fs::exists(summary_file)) continue;
    if (stale && fs::last_write_time(summary_file, ec) == *stale) continue;
    if (auto summary = read_summary(summary_file)) {
      // Everything the plant sent came before the summary: take it, then nothing more.
      std::this_thread::sleep_for(300ms);
      feeding = false;
      feeder.join();
      wire::PlantTruth t;
      while (truth_reader->take(t)) store.add_truth(t);
      store.set_summary(*summary);
      spdlog::info("summary.json: ok {}; {} samples, RMSE {:.3f} um", summary->value("ok", false), store.samples(),
                   store.rmse_cartesian() * 1e6);
    }
  }
  feeding = false;
  if (feeder.joinable()) feeder.join();
  server.stop();
  return dds::exit_ok;
}
