// hil-batch: one lockstep run of a scenario in this process, without DDS (batch_run.hpp). The
// launcher's `hil batch` runs many of these side by side; this is one of them.

#include "hil/dds/node.hpp"
#include "hil/supervisor/batch_run.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"hil-batch: one lockstep run of a scenario in one process, without DDS"};
  std::string scenario_path, out, log_level = "warn";
  std::vector<std::string> sets;
  app.add_option("--scenario", scenario_path, "scenario YAML")->required();
  app.add_option("--out", out, "results folder")->required();
  app.add_option("--set", sets, "KEY=VALUE: a scenario key changed for this run (repeatable)")->take_all();
  app.add_option("--log-level", log_level, "log level")->capture_default_str();
  bool record = false;
  app.add_flag("--record", record, "write record.sqlite, every topic of the run (hil replay reads it)");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_default_logger(spdlog::stderr_color_mt("batch"));
  spdlog::set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::set_level(spdlog::level::from_str(log_level));
  try {
    std::vector<hil::supervisor::ScenarioOverride> overrides;
    for (const auto& s : sets) overrides.push_back(hil::supervisor::parse_override(s));
    const auto scenario = hil::supervisor::load_scenario(scenario_path, overrides);
    // Ctrl-C, or `hil batch` stopping: the run ends "interrupted" with what it recorded.
    hil::dds::install_stop_handlers();
    return hil::supervisor::run_in_process(scenario, out, [] { return hil::dds::stop_requested(); }, record);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil-batch: %s\n", e.what());
    return 2;
  }
}
