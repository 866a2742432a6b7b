// hil-view's work (view_session.hpp): the live view fed from a run's DDS domain, or played back
// from its record.

#include "view_session.hpp"

#include "hil/dds/run_protocol.hpp"
#include "hil/supervisor/live_view.hpp"
#include "hil/supervisor/live_view_server.hpp"
#include "hil/supervisor/run_tools.hpp"
#include "hil/supervisor/scenario.hpp"
#include "hil/supervisor/topic_record.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <thread>
#include <vector>

namespace hil::view {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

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

// Binds the page's port; false, saying why, if it cannot.
bool started(supervisor::LiveViewServer& server) {
  try {
    server.start();
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-view: %s\n", e.what());
    return false;
  }
}

// `hil replay RUN --view`: the record, paced at `speed`, into a view without the run's verbs.
}  // namespace

int replay_into_view(const std::string& run, const PageOptions& page, double speed, bool exit_when_done) {
  const fs::path file = fs::is_directory(run) ? fs::path(run) / supervisor::kRecordFile : fs::path(run);
  std::unique_ptr<supervisor::RecordReader> record;
  supervisor::Scenario scenario;
  try {
    record = std::make_unique<supervisor::RecordReader>(file.string());
    // The scenario as the run had it: the file and the run's --set edits.
    std::vector<supervisor::ScenarioOverride> overrides;
    const auto edits = nlohmann::json::parse(record->meta("scenario_set"), nullptr, false);
    if (edits.is_object()) {
      for (const auto& [k, v] : edits.items()) overrides.push_back({k, v.get<std::string>()});
    }
    scenario = supervisor::load_scenario(record->meta("scenario"), overrides);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-view: %s\n", e.what());
    return dds::exit_bad_input;
  }
  const fs::path folder = file.parent_path();
  std::vector<wire::PlantTruth> truths;
  record->each_truth([&](const wire::PlantTruth& t) { truths.push_back(t); });
  // The run's length is known: the summary's, else as far as the record goes.
  supervisor::LiveViewConfig config = supervisor::live_view_config(scenario, folder.filename().string(), record->meta("run_id"));
  const auto summary = read_summary(folder / "summary.json");
  if (summary && summary->contains("duration_s")) {
    config.duration_s = (*summary)["duration_s"].get<double>();
  } else if (!truths.empty()) {
    config.duration_s = truths.back().sim_time;
  }
  supervisor::LiveStore store(config);

  // The plan whole, the answers by the step they answer, the statuses by simulated time; then
  // the plant's records one by one at the record's pace.
  record->each_chunk([&](const wire::TrajectoryChunk& c) { store.add_chunk(c); });
  std::multimap<std::uint64_t, wire::TorqueCommand> answers;
  record->each_command([&](const wire::TorqueCommand& c, double) {
    answers.emplace(c.answers_sequence == wire::kAnswersNothing ? 0 : c.answers_sequence, c);
  });
  std::vector<wire::NodeStatus> statuses;
  record->each_status([&](const wire::NodeStatus& s, double) { statuses.push_back(s); });
  std::stable_sort(statuses.begin(), statuses.end(),
                   [](const wire::NodeStatus& a, const wire::NodeStatus& b) { return a.sim_time < b.sim_time; });
  std::vector<wire::ContactWrench> wrenches;
  record->each_wrench([&](const wire::ContactWrench& w, double) { wrenches.push_back(w); });

  supervisor::LiveViewServerOptions so;
  so.port = page.port;
  so.assets_dir = page.assets_dir;
  so.dygraphs_dir = page.dygraphs_dir;
  so.mode = "replay";
  supervisor::LiveViewServer server(store, so);
  if (!started(server)) return dds::exit_bad_input;
  std::printf("live view: %s (replaying %s, %zu steps, at %gx)\n", server.url().c_str(), file.c_str(), truths.size(),
              speed);
  std::fflush(stdout);

  std::size_t next_truth = 0, next_status = 0, next_wrench = 0;
  supervisor::PacedFeed feed(
      [&]() -> std::optional<double> {
        if (next_truth >= truths.size()) return std::nullopt;
        const wire::PlantTruth& t = truths[next_truth++];
        const auto [from, to] = answers.equal_range(t.sequence_number);
        for (auto it = from; it != to; ++it) store.add_command(it->second);
        while (next_status < statuses.size() && statuses[next_status].sim_time <= t.sim_time) {
          store.add_status(statuses[next_status++]);
        }
        while (next_wrench < wrenches.size() && wrenches[next_wrench].apply_time <= t.sim_time) {
          store.add_wrench(wrenches[next_wrench++]);
        }
        store.add_truth(t);
        return t.sim_time;
      },
      speed);
  bool summarized = false;
  while (!dds::stop_requested()) {
    std::this_thread::sleep_for(100ms);
    if (!feed.done() || summarized) continue;
    summarized = true;
    for (; next_status < statuses.size(); ++next_status) store.add_status(statuses[next_status]);
    if (summary) store.set_summary(*summary);
    std::printf("hil-view: replayed %zu steps: RMSE %.3f um over %llu samples\n", truths.size(),
                store.rmse_cartesian() * 1e6, static_cast<unsigned long long>(store.samples()));
    std::fflush(stdout);
    if (exit_when_done) break;
  }
  feed.stop();
  server.stop();
  return dds::exit_ok;
}

int watch_run(const dds::NodeOptions& node, const std::string& scenario_path, const std::string& results,
              const PageOptions& page, bool read_only) {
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
    participant = dds::Participant::create(dds::parse_vendor(node.vendor),
                                           dds::participant_options(node, wire::NodeRole::tool));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-view: %s\n", e.what());
    return dds::exit_failed;
  }
  auto& p = *participant;
  auto truth_reader = p.create_reader(dds::topics::plant_truth, dds::profiles::plant_truth());
  auto chunk_reader = p.create_reader(dds::topics::trajectory, dds::profiles::trajectory());
  auto status_reader = p.create_reader(dds::topics::node_status, dds::profiles::node_status());
  // Compatible with every controller's offer, and it acknowledges none (qos.hpp).
  auto command_reader = p.create_reader(dds::topics::torque_command, dds::profiles::torque_command_monitor());
  std::unique_ptr<dds::Reader<wire::ContactWrench>> wrench_reader;

  const supervisor::ToolTarget target{node.domain_id, "run " + run_name + " (domain " + std::to_string(node.domain_id) + ")",
                                      node.security_dir, node.vendor};
  supervisor::LiveViewServerOptions so;
  so.port = page.port;
  so.assets_dir = page.assets_dir;
  so.dygraphs_dir = page.dygraphs_dir;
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
  if (!started(server)) return dds::exit_bad_input;
  std::printf("live view: %s\n", server.url().c_str());
  std::fflush(stdout);

  // The plant's records are reliable and kept whole: a reader that falls behind holds the plant
  // back. This thread does nothing but take and store.
  std::atomic<bool> feeding{true};
  // A view that joins a run already going takes the steps it missed, and the plan before them,
  // from the run's record (committed every 250 ms), then the live ones after them: its figures
  // are still over every step, summary.json's.
  const fs::path record_file = results.empty() ? fs::path() : fs::path(results) / supervisor::kRecordFile;
  std::thread feeder([&] {
    std::uint64_t truths = 0;
    std::uint64_t next_step = 0;  // the next step the store takes: older ones are in it already
    std::deque<wire::PlantTruth> live;
    std::deque<wire::TrajectoryChunk> live_chunks;
    bool caught_up = false;
    std::optional<Clock::time_point> catching_up_since;
    // Until told to stop, then once more: what came meanwhile is taken too.
    for (bool last = false; !last;) {
      last = !feeding || dds::stop_requested();
      bool any = false;
      wire::PlantTruth t;
      while (truth_reader->take(t)) {
        live.push_back(t);
        any = true;
        ++truths;
      }
      wire::TrajectoryChunk c;
      while (chunk_reader->take(c)) live_chunks.push_back(c);
      if (!caught_up) {
        // Until the first live step is known (none comes once the run is over), the record is
        // read as far as it goes.
        const bool live_known = !live.empty();
        const std::uint64_t first_live = live_known ? live.front().sequence_number : UINT64_MAX;
        if (live_known && (first_live == 0 || record_file.empty() || !fs::exists(record_file))) {
          caught_up = true;
        } else if (!record_file.empty() && fs::exists(record_file)) {
          if (live_known && !catching_up_since) catching_up_since = Clock::now();
          try {
            const supervisor::RecordReader record(record_file.string());
            record.each_chunk([&](const wire::TrajectoryChunk& rc) { store.add_chunk(rc); });  // known ones: ignored
            record.each_truth(
                [&](const wire::PlantTruth& rt) {
                  if (rt.sequence_number != next_step || rt.sequence_number >= first_live) return;
                  store.add_truth(rt);
                  ++next_step;
                },
                next_step);
          } catch (const supervisor::RecordError& e) {
            // A record being created or checkpointed can refuse a reader for a moment: again.
            spdlog::debug("the record is not readable yet: {}", e.what());
          }
          // The record commits every 250 ms: a step it does not hold within 15 s is lost to the view.
          if (live_known && (next_step >= first_live || Clock::now() - *catching_up_since > 15s)) {
            if (next_step < first_live) {
              spdlog::warn("joined at step {}: only steps 0-{} are in {}; the view's figures miss the others", first_live,
                           next_step, record_file.string());
            } else {
              spdlog::info("joined at step {}: steps 0-{} from {}", first_live, next_step, record_file.string());
            }
            caught_up = true;
          }
        }
      }
      if (caught_up) {
        for (; !live_chunks.empty(); live_chunks.pop_front()) store.add_chunk(live_chunks.front());
        for (; !live.empty(); live.pop_front()) {
          if (live.front().sequence_number >= next_step) store.add_truth(live.front());
        }
      }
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
      if (!any && !last) truth_reader->wait(caught_up ? 20ms : 100ms);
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
      // Everything the plant sent came before the summary: take it all (a view catching up may
      // be behind), then nothing more.
      const auto want = summary->value("samples", std::uint64_t{0});
      const auto until = Clock::now() + 10s;
      while (store.samples() < want && Clock::now() < until) std::this_thread::sleep_for(50ms);
      feeding = false;
      feeder.join();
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

}  // namespace hil::view
