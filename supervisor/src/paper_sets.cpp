// `hil reproduce` (launcher.hpp): the papers' experiment sets (supervisor/scenarios/papers/sets.yaml),
// each run over DDS or in one process, our figures beside the paper's.

#include "launcher.hpp"

#include "hil/dds/node.hpp"
#include "hil/robots/spider4.hpp"
#include "hil/supervisor/batch_sweep.hpp"
#include "hil/supervisor/paper_comparison.hpp"
#include "hil/supervisor/scenario.hpp"
#include "hil/yaml/strict.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hil::launch {

namespace fs = std::filesystem;

namespace {

// One run of a paper's experiment set: its scenario (absolute), robot and the paper's figures
// (one value, or a range [low, high]).
struct SetRun {
  std::string scenario;
  std::string robot;
  std::map<std::string, std::vector<double>> paper;
};
struct PaperSet {
  std::string title;
  std::vector<std::string> sets;    // KEY=VALUE edits of every run's scenario (the set's `set:`)
  std::vector<std::string> sweeps;  // KEY=V1,V2,...: every run once per value (a study's `sweep:`)
  std::size_t combinations = 1;     // runs per scenario: the product of the sweeps' lengths
  std::vector<SetRun> runs;
};

struct SetsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads and checks one set of a sets file before any run starts: every key the rows need is
// there, every scenario loads and its program plans. Scenario paths are relative to the file.
// Throws SetsError naming the file, the line and the field (set.runs[i].key) expected.
PaperSet read_paper_set(const fs::path& sets_file, const std::string& set_name) {
  return yaml::rethrow_as<SetsError>([&] {
    const std::string file = sets_file.string();
    const yaml::Document doc = yaml::Document::load_file(file, "sets file");
    yaml::Map sets = doc.root().map("a mapping of set names to sets");
    std::string names;
    for (const auto& e : sets.entries()) names += (names.empty() ? "" : ", ") + e.key;
    if (!sets.has(set_name)) sets.fail("no set '" + set_name + "' (sets: " + names + ")");
    yaml::Map set = sets[set_name].map("a mapping with 'title', 'runs' and, if it changes them, 'set' or 'sweep'");
    set.only({"title", "runs", "set", "sweep"});
    PaperSet out;
    const yaml::Value title = set["title"];
    out.title = title.text();
    title.require(!out.title.empty(), "expected the set's title");
    // Scenario keys every run of the set changes, as `hil run --set` does (the same scenario
    // files serve the calibrated and the uncalibrated machine).
    std::vector<supervisor::ScenarioOverride> overrides;
    if (const yaml::Value edits = set["set"]) {
      yaml::Map m = edits.map("a mapping of scenario keys (dotted, e.g. plant.geometry_offset_m) to values");
      for (auto& [key, value] : m.entries()) {
        overrides.push_back({key, value.text()});
        out.sets.push_back(key + "=" + overrides.back().value);
      }
    }
    // A study beyond the papers: every run once per value of each swept key, in one process.
    if (const yaml::Value sweep = set["sweep"]) {
      yaml::Map m = sweep.map("a mapping of scenario keys to lists of values, e.g. {plant.geometry_offset_m: [0, 1e-6]}");
      for (auto& [key, values] : m.entries()) {
        values.require(values.is_sequence() && values.size() > 0, "expected a list of values");
        std::string list;
        for (std::size_t i = 0; i < values.size(); ++i) list.append(i == 0 ? "" : ",").append(values.item(i).text());
        out.sweeps.push_back(key + "=" + list);
        overrides.push_back({key, values.item(0).text()});  // the runs' checks below, with the first value
        out.combinations *= values.size();
      }
    }
    const bool study = !out.sweeps.empty();
    const yaml::Value runs = set["runs"];
    if (!runs || !runs.is_sequence() || runs.size() == 0) {
      runs.fail("expected a list of runs, each {scenario: FILE, paper: {...}}");
    }
    std::map<std::string, std::size_t> stems;  // each run's results folder is named for its scenario
    for (std::size_t i = 0; i < runs.size(); ++i) {
      yaml::Map r = runs.item(i).map("a mapping {scenario: FILE, paper: {...}}");
      r.only({"scenario", "paper"});
      const yaml::Value scenario = r["scenario"];
      SetRun run;
      const std::string relative = scenario.text();
      scenario.require(!relative.empty(), "expected a scenario file, relative to " + file);
      run.scenario = (sets_file.parent_path() / relative).lexically_normal().string();
      const std::string stem = fs::path(run.scenario).stem().string();
      if (const auto [it, fresh] = stems.emplace(stem, i); !fresh) {
        scenario.fail(stem + " is also runs[" + std::to_string(it->second) +
                      "]'s name; their results folders would be the same");
      }
      supervisor::Scenario s;
      try {
        s = supervisor::load_scenario(run.scenario, overrides);
        check_program(s);
      } catch (const std::exception& e) {
        scenario.fail(e.what());
      }
      run.robot = s.robot;
      const std::string for_run = " for this run (" + stem + ", " + s.robot + ")";
      const auto& keys = supervisor::paper_criteria(s.robot);
      std::vector<std::string> known;
      std::string required;
      for (const auto& pk : keys) {
        known.emplace_back(pk.key);
        if (pk.required) required += (required.empty() ? "" : ", ") + std::string(pk.key);
      }
      if (study && !r["paper"]) {  // a study's run may have no figure of the papers to stand beside
        out.runs.push_back(std::move(run));
        continue;
      }
      yaml::Map paper = r["paper"].map("the paper's figures" + for_run + ", a mapping with " + required);
      paper.only(known);
      for (auto& [key, value] : paper.entries()) {
        const auto pk = std::find_if(keys.begin(), keys.end(), [&](const auto& k) { return key == k.key; });
        if (pk->range) {
          const std::vector<double> range = value.numbers(2, "[low, high]");
          value.require(range[0] <= range[1], "expected [low, high] with low <= high");
          run.paper[key] = range;
        } else {
          run.paper[key] = {value.number()};
        }
      }
      for (const auto& pk : keys) {
        if (pk.required && !run.paper.count(pk.key)) {
          paper[pk.key].fail("missing (expected the paper's " + std::string(pk.what) + for_run + ")");
        }
      }
      out.runs.push_back(std::move(run));
    }
    return out;
  });
}

}  // namespace

// Runs one of the papers' experiment sets and prints our figures beside the paper's.
int reproduce(const std::string& set_name, const std::string& sets_path, const std::string& out_root,
              std::optional<int> pinned_domain, const std::string& log_level, bool in_process) {
  const fs::path sets_file =
      sets_path.empty() ? fs::path(supervisor::project_root()) / "supervisor" / "scenarios" / "papers" / "sets.yaml"
                        : fs::path(sets_path);
  PaperSet set;
  try {
    set = read_paper_set(sets_file, set_name);
  } catch (const SetsError& e) {
    std::fprintf(stderr, "hil reproduce: %s\n", e.what());
    return 2;
  }
  const std::string root = out_root.empty()
                               ? (fs::path(supervisor::project_root()) / "results" / (set_name + "-" + timestamp())).string()
                               : out_root;
  if (!set.sweeps.empty() && !in_process) {
    // Same numbers in one process as over DDS (lockstep), in a fraction of the time.
    std::printf("hil reproduce: %s sweeps %zu runs: in one process (as with --batch)\n", set_name.c_str(),
                set.runs.size() * set.combinations);
    in_process = true;
  }
  struct Row {
    const SetRun* run;
    std::optional<nlohmann::json> ours;
    int status;
    std::string out;    // its results folder
    std::string label;  // its scenario's name, and in a study the swept values it ran with
  };
  std::vector<Row> rows;
  // A run as it ended: its summary.json, if it wrote one that parses.
  const auto add_row = [&](const SetRun& run, int status, const std::string& out) {
    Row row{&run, std::nullopt, status, out, fs::path(run.scenario).stem().string()};
    if (std::ifstream in(fs::path(out) / "summary.json"); in) {
      try {
        row.ours = nlohmann::json::parse(in);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "hil reproduce: %s/summary.json: %s\n", out.c_str(), e.what());
      }
    }
    for (const auto& sweep : set.sweeps) {
      const std::string key = sweep.substr(0, sweep.find('='));
      if (!row.ours || !row.ours->contains("scenario_set") || !row.ours->at("scenario_set").contains(key)) continue;
      row.label.append(" ").append(key.substr(key.rfind('.') + 1)).append("=");
      row.label.append(row.ours->at("scenario_set").at(key).get<std::string>());
    }
    rows.push_back(std::move(row));
  };
  if (in_process) {
    // The same lockstep numbers without DDS (hil batch), every run side by side.
    supervisor::BatchRequest request;
    for (const auto& r : set.runs) request.scenarios.push_back(r.scenario);
    request.sets = set.sets;  // one value each: every run once, with the set's edits
    request.sets.insert(request.sets.end(), set.sweeps.begin(), set.sweeps.end());
    request.out = root;
    request.batch_binary = std::string(HIL_BUILD_DIR) + "/supervisor/hil-batch";
    request.stop_requested = [] { return dds::stop_requested(); };
    spdlog::set_level(spdlog::level::warn);  // checking every run's plan would say each one
    std::vector<supervisor::BatchOutcome> outcomes;
    try {
      supervisor::run_batch(request, &outcomes);
    } catch (const supervisor::ScenarioError& e) {
      std::fprintf(stderr, "hil reproduce: %s\n", e.what());
      return 2;
    }
    // In run_batch's order: scenario by scenario, every combination of the sweeps for each.
    for (std::size_t i = 0; i < set.runs.size() * set.combinations && i < outcomes.size(); ++i) {
      if (outcomes[i].status >= 0) add_row(set.runs[i / set.combinations], outcomes[i].status, outcomes[i].out);
    }
  }
  for (const auto& r : set.runs) {
    if (in_process) break;
    // Ctrl-C stops the set, not only the run going: the next run would be stopped as it starts.
    if (dds::stop_requested()) break;
    const std::string out = (fs::path(root) / fs::path(r.scenario).stem()).string();
    RunRequest request;
    request.scenario = r.scenario;
    request.sets = set.sets;
    request.out = out;
    request.pinned_domain = pinned_domain;
    request.log_level = log_level;
    add_row(r, run(request), out);
  }
  // Every figure the paper gives for a run (its tables' rows and what its figures show), ours
  // beside it with the ratio: printed, and kept in the set's folder (beside_paper.json), from
  // which supervisor/paper_figures.py draws ours in the papers' layout (beside_paper.md).
  int width = 30;  // of the run column: the longest name printed
  for (const auto& r : rows) width = std::max(width, static_cast<int>(r.label.size()));
  const auto print_beside_paper = [&](const std::vector<Row>& printed) {
    // SPIDER4's K_s back in Table II's motor-side scale: the gearhead of the shipped parameters.
    const robots::Spider4Parameters spider4 =
        robots::load_spider4_parameters(robots::default_parameter_dir() + "/spider4/spider4.yaml");
    const double gear_ratio = spider4.gear_ratio;
    const bool any = std::any_of(set.runs.begin(), set.runs.end(), [](const SetRun& r) { return !r.paper.empty(); });
    if (any) {
      std::printf("\nBeside the paper, criterion by criterion (errors from the encoders, as the paper; ratio = ours / paper)\n");
      std::printf("%-*s | %-30s | %-20s | %-20s | %s\n", width, "run", "criterion", "simulated", "paper", "ratio");
    }
    nlohmann::json record = {{"title", set.title},
                             {"gear_ratio", gear_ratio},
                             {"torque_limit_nm", spider4.parallel_torque_limit},
                             {"runs", nlohmann::json::array()}};
    record["sweep"] = nlohmann::json::array();
    for (const auto& sweep : set.sweeps) record["sweep"].push_back(sweep.substr(0, sweep.find('=')));
    for (const auto& r : printed) {
      const std::string& stem = r.label;
      const auto lines =
          supervisor::compare_with_paper(r.run->robot, r.run->paper, r.ours ? *r.ours : nlohmann::json::object(), gear_ratio);
      nlohmann::json criteria = nlohmann::json::array();
      for (const auto& l : lines) {
        std::printf("%-*s | %-30s | %-20s | %-20s | %s\n", width, stem.c_str(), l.criterion.c_str(), l.ours.c_str(),
                    l.paper.c_str(), l.ratio.c_str());
        criteria.push_back({{"key", l.key}, {"criterion", l.criterion}, {"ours", l.ours_values},
                            {"paper", l.paper_values}, {"ratio", l.ratio}});
      }
      record["runs"].push_back({{"run", stem},
                                {"scenario", fs::path(r.run->scenario).stem().string()},
                                {"folder", fs::path(r.out).filename().string()},
                                {"robot", r.run->robot},
                                {"ok", r.status == 0},
                                {"criteria", criteria}});
    }
    std::printf("\n");
    const fs::path file = fs::path(root) / "beside_paper.json";
    fs::create_directories(root);
    std::ofstream(file) << record.dump(2) << "\n";
    const std::string cmd = "/usr/bin/python3 '" + supervisor::project_root() + "/supervisor/paper_figures.py' '" + root + "'";
    std::fflush(stdout);  // the table before what the script prints
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "hil reproduce: supervisor/paper_figures.py failed on %s (beside_paper.json is kept)\n", root.c_str());
    }
  };
  const double rad2deg = 180.0 / 3.14159265358979323846;
  std::printf("\n%s\n", set.title.c_str());
  // The papers measured from the encoders through the nominal kinematics: that column first,
  // the true pose (which only a simulation knows) beside it.
  std::printf("%-*s | %-42s | %-42s | %-34s\n", width, "run", "simulated, from the encoders", "simulated, true pose",
              "paper (measured on the machine)");
  for (const auto& r : rows) {
    const auto p = [&](const char* k) { return r.run->paper.count(k) ? r.run->paper.at(k).at(0) : 0.0; };
    const auto format_ours = [&](const nlohmann::json* s, char* text, std::size_t size) {
      if (s == nullptr || !s->is_object()) return;
      const auto v = [&](const char* k) { return s->value(k, 0.0); };
      if (r.run->robot == "arrow") {
        std::snprintf(text, size, "C %.3g m, R %.3g deg, J %.3g m", v("rmse_cartesian_m"), v("rmse_rotational_deg"),
                      v("rmse_joint"));
      } else {
        std::snprintf(text, size, "J %.4f deg, C %.4f cm", v("rmse_joint") * rad2deg, v("rmse_cartesian_m") * 100);
      }
    };
    char ours[128] = "(no summary)", encoders[128] = "(no summary)", paper[128];
    format_ours(r.ours ? &*r.ours : nullptr, ours, sizeof ours);
    format_ours(r.ours && r.ours->contains("measured_from_encoders") ? &r.ours->at("measured_from_encoders") : nullptr,
                encoders, sizeof encoders);
    if (r.run->paper.empty()) {
      std::snprintf(paper, sizeof paper, "(a study: no figure of theirs)");
    } else if (r.run->robot == "arrow") {
      std::snprintf(paper, sizeof paper, "C %.3g m, R %.3g deg, J %.3g m", p("rmse_cartesian_m"),
                    p("rmse_rotational_deg"), p("rmse_joint_m"));
    } else {
      if (r.run->paper.count("rmse_cartesian_cm")) {
        std::snprintf(paper, sizeof paper, "J %.4f deg, C %.4f cm", p("rmse_joint_deg"), p("rmse_cartesian_cm"));
      } else {
        std::snprintf(paper, sizeof paper, "J %.4f deg", p("rmse_joint_deg"));
      }
    }
    std::printf("%-*s | %-42s | %-42s | %-34s%s\n", width, r.label.c_str(), encoders, ours, paper,
                r.status == 0 ? "" : "  (run FAILED)");
  }
  print_beside_paper(rows);
  std::printf("results in %s\n", root.c_str());
  if (rows.size() < set.runs.size() * set.combinations) {
    std::fprintf(stderr, "hil reproduce: interrupted after %zu of %zu runs; the others were not started\n",
                 rows.size(), set.runs.size() * set.combinations);
    return 1;
  }
  return std::all_of(rows.begin(), rows.end(), [](const Row& r) { return r.status == 0; }) ? 0 : 1;
}
}  // namespace hil::launch
