#include "hil/supervisor/batch_sweep.hpp"

#include "hil/supervisor/batch_run.hpp"

#include "hil/supervisor/scenario.hpp"
#include "hil/supervisor/subprocess.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

namespace hil::supervisor {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using nlohmann::json;

struct Sweep {
  std::string key;
  std::vector<std::string> values;
};

// KEY=V1,V2,...; commas inside [...] or {...} belong to the value.
Sweep parse_sweep(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw ScenarioError("--set '" + text + "': expected KEY=V1,V2,... (e.g. plant.geometry_offset_m=0,0.0001)");
  }
  Sweep s{text.substr(0, eq), {}};
  int depth = 0;
  std::string value;
  for (const char c : text.substr(eq + 1)) {
    if (c == '[' || c == '{') ++depth;
    if (c == ']' || c == '}') --depth;
    if (c == ',' && depth == 0) {
      s.values.push_back(value);
      value.clear();
    } else {
      value += c;
    }
  }
  s.values.push_back(value);
  if (std::any_of(s.values.begin(), s.values.end(), [](const std::string& v) { return v.empty(); })) {
    throw ScenarioError("--set '" + text + "': an empty value");
  }
  return s;
}

// A folder name from a value: what a shell and a file system take without quoting.
std::string tag(const std::string& key, const std::string& value) {
  std::string t = key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1) + "=" + value;
  for (char& c : t) {
    const bool plain = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_' || c == '=';
    if (!plain) c = '_';
  }
  return t;
}

struct PlannedRun {
  std::string name;
  std::string scenario;
  std::vector<ScenarioOverride> overrides;
  fs::path out;
  int status = -1;
  std::optional<json> summary;
};

std::string timestamp() {
  char text[32];
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::strftime(text, sizeof text, "%Y%m%d-%H%M%S", &tm);
  return text;
}

void progress(std::size_t done, std::size_t failed, std::size_t running, std::size_t total, Clock::time_point start) {
  constexpr int kWidth = 30;
  const int filled = total == 0 ? kWidth : static_cast<int>(kWidth * done / total);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const bool tty = ::isatty(STDOUT_FILENO) != 0;
  std::printf("%s[%s] %zu/%zu runs done, %zu running, %zu failed, %.1f s", tty ? "\r" : "", bar.c_str(), done, total,
              running, failed, wall);
  if (!tty || done == total) std::printf("\n");
  std::fflush(stdout);
}

double figure_of(const json& s, const std::string& key) {
  const json* v = &s;
  for (std::size_t a = 0, b; a <= key.size(); a = b + 1) {
    b = key.find('.', a);
    if (b == std::string::npos) b = key.size();
    const std::string part = key.substr(a, b - a);
    if (!v->is_object() || !v->contains(part)) return std::numeric_limits<double>::quiet_NaN();
    v = &(*v)[part];
  }
  return v->is_number() ? v->get<double>() : std::numeric_limits<double>::quiet_NaN();
}

// batch.csv and batch.md: one row per run, the swept values, then the figures `hil compare` shows.
void write_table(const fs::path& root, const std::vector<PlannedRun>& runs, const std::vector<Sweep>& sweeps) {
  std::ofstream csv(root / "batch.csv"), md(root / "batch.md");
  csv.precision(17);
  csv << "run,scenario";
  md << "| run | scenario";
  for (const auto& s : sweeps) {
    csv << "," << s.key;
    md << " | " << s.key;
  }
  csv << ",robot,law,feed_mm_min,rmse_cartesian_m,mse_cartesian_m,rmse_joint,mse_joint,max_cartesian_error_m,"
         "encoders_rmse_cartesian_m,encoders_rmse_joint,samples,ok\n";
  md << " | robot | law | feed | RMSE_C µm | MSE_C µm | RMSE_J | MSE_J | max_C µm | RMSE_C µm (encoders) | ok |\n|---|---";
  for (std::size_t i = 0; i < sweeps.size(); ++i) md << "|---";
  md << "|---|---|---|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& r : runs) {
    const std::string scenario = fs::path(r.scenario).stem().string();
    csv << r.name << "," << scenario;
    md << "| " << r.name << " | " << scenario;
    for (const auto& s : sweeps) {
      std::string v;
      for (const auto& o : r.overrides) {
        if (o.key == s.key) v = o.value;
      }
      csv << ",\"" << v << "\"";
      md << " | " << v;
    }
    if (!r.summary) {
      csv << ",,,,,,,,,,,,no\n";
      md << " | | | | | | | | | | no (status " << r.status << ") |\n";
      continue;
    }
    const json& s = *r.summary;
    const std::string law = s["controllers"].empty() ? "" : s["controllers"][0].value("law", "");
    const std::string feed = s["feed_mm_min"].is_null() ? "program" : std::to_string(s["feed_mm_min"].get<int>());
    const auto f = [&](const char* k) { return figure_of(s, k); };
    csv << "," << s.value("robot", "") << "," << law << "," << feed << "," << f("rmse_cartesian_m") << ","
        << f("mse_cartesian_m") << "," << f("rmse_joint") << "," << f("mse_joint") << "," << f("max_cartesian_error_m")
        << "," << f("measured_from_encoders.rmse_cartesian_m") << "," << f("measured_from_encoders.rmse_joint") << ","
        << s.value("samples", 0) << "," << (s.value("ok", false) ? "yes" : "no") << "\n";
    char row[512];
    std::snprintf(row, sizeof row, " | %s | %s | %s | %.3f | %.3f | %.6g | %.6g | %.3f | %.3f | %s |\n",
                  s.value("robot", "").c_str(), law.c_str(), feed.c_str(), f("rmse_cartesian_m") * 1e6,
                  f("mse_cartesian_m") * 1e6, f("rmse_joint"), f("mse_joint"), f("max_cartesian_error_m") * 1e6,
                  f("measured_from_encoders.rmse_cartesian_m") * 1e6, s.value("ok", false) ? "yes" : "no");
    md << row;
  }
}

}  // namespace

int run_batch(const BatchRequest& request, std::vector<BatchOutcome>* outcomes) {
  std::vector<Sweep> sweeps;
  for (const auto& text : request.sets) sweeps.push_back(parse_sweep(text));
  const fs::path root = request.out.empty() ? fs::path(project_root()) / "results" / ("batch-" + timestamp())
                                            : fs::path(request.out);

  // Every run, checked before any starts.
  std::vector<PlannedRun> runs;
  std::size_t combinations = 1;
  for (const auto& s : sweeps) combinations *= s.values.size();
  for (const auto& scenario : request.scenarios) {
    for (std::size_t c = 0; c < combinations; ++c) {
      PlannedRun r;
      r.scenario = scenario;
      std::size_t rest = c;
      for (auto s = sweeps.rbegin(); s != sweeps.rend(); ++s) {
        const std::string& v = s->values[rest % s->values.size()];
        rest /= s->values.size();
        r.overrides.insert(r.overrides.begin(), {s->key, v});
      }
      Scenario loaded;
      try {
        loaded = load_scenario(scenario, r.overrides);
      } catch (const ScenarioError& e) {
        std::string with;
        for (const auto& o : r.overrides) with += " --set " + o.key + "=" + o.value;
        throw ScenarioError(std::string(e.what()) + (with.empty() ? "" : " (in the run with" + with + ")"));
      }
      (void)batch_plan(loaded);
      // (appended, not "_" + tag(): GCC 12 warns falsely (-Wrestrict) on the temporary)
      r.name = loaded.name;
      for (const auto& o : r.overrides) r.name.append("_").append(tag(o.key, o.value));
      r.out = root / r.name;
      runs.push_back(std::move(r));
    }
  }
  for (std::size_t i = 0; i < runs.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (runs[i].out == runs[j].out) {
        throw ScenarioError("two runs of the batch would write " + runs[i].out.string() +
                            " (the same scenario name and values): give the scenarios different names");
      }
    }
  }
  const int jobs = request.jobs > 0 ? request.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  fs::create_directories(root);
  std::printf("hil batch: %zu run(s), %d at a time, without DDS -> %s\n", runs.size(), jobs, root.c_str());
  std::fflush(stdout);

  // A job: hil-batch, then the plots and report of its folder.
  struct Job {
    std::size_t run;
    std::unique_ptr<Subprocess> process;
    bool reporting = false;
  };
  std::vector<Job> going;
  std::size_t next = 0, done = 0, failed = 0;
  const auto start = Clock::now();
  bool stopped = false;
  progress(0, 0, 0, runs.size(), start);
  while (done < runs.size()) {
    if (!stopped && request.stop_requested()) {
      stopped = true;
      std::fprintf(stderr, "\nhil batch: interrupted; %zu run(s) not started\n", runs.size() - next);
      for (auto& j : going) j.process->signal(SIGTERM);
      done += runs.size() - next;
      failed += runs.size() - next;
      next = runs.size();
    }
    while (!stopped && next < runs.size() && static_cast<int>(going.size()) < jobs) {
      PlannedRun& r = runs[next];
      fs::create_directories(r.out / "logs");
      std::vector<std::string> argv{request.batch_binary, "--scenario", r.scenario, "--out", r.out.string()};
      for (const auto& o : r.overrides) argv.insert(argv.end(), {"--set", o.key + "=" + o.value});
      if (request.record) argv.emplace_back("--record");
      Subprocess::Options o;
      o.capture_stdout = true;
      o.stderr_file = (r.out / "logs" / "batch.log").string();
      going.push_back({next, std::make_unique<Subprocess>(argv, o)});
      ++next;
    }
    bool any = false;
    for (auto it = going.begin(); it != going.end();) {
      while (it->process->read_line(0ms)) {
      }
      const auto status = it->process->wait(0ms);
      if (!status) {
        ++it;
        continue;
      }
      any = true;
      PlannedRun& r = runs[it->run];
      if (!it->reporting) {
        std::ofstream(r.out / "batch-run.txt") << it->process->transcript();
        r.status = *status;
        if (request.report && !stopped && fs::exists(r.out / "summary.json")) {
          Subprocess::Options o;
          o.capture_stdout = true;
          o.stderr_file = (r.out / "logs" / "report.log").string();
          it->process = std::make_unique<Subprocess>(
              std::vector<std::string>{"/usr/bin/python3", project_root() + "/supervisor/report.py", r.out.string()}, o);
          it->reporting = true;
          ++it;
          continue;
        }
      } else if (*status != 0 && r.status == 0) {
        r.status = 1;  // a run without its report is not a finished run; the records stay
        std::fprintf(stderr, "\nhil batch: report.py failed on %s (log: %s)\n", r.out.c_str(),
                     (r.out / "logs" / "report.log").c_str());
      }
      if (std::ifstream in(r.out / "summary.json"); in) {
        try {
          r.summary = json::parse(in);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "\nhil batch: %s/summary.json: %s\n", r.out.c_str(), e.what());
        }
      }
      if (r.status != 0) {
        ++failed;
        // Its last words, so that a refused scenario says why on the console and not only in its log.
        std::string last, line;
        for (std::ifstream log(r.out / "logs" / "batch.log"); std::getline(log, line);) {
          if (!line.empty()) last = line;
        }
        if (!last.empty() && !stopped) {
          std::fprintf(stderr, "\nhil batch: %s failed (status %d): %s\n", r.out.filename().c_str(), r.status,
                       last.c_str());
        }
      }
      ++done;
      it = going.erase(it);
      progress(done, failed, going.size(), runs.size(), start);
    }
    if (!any) std::this_thread::sleep_for(5ms);
  }

  if (outcomes != nullptr) {
    for (const auto& r : runs) outcomes->push_back({r.scenario, r.out.string(), r.status});
  }
  write_table(root, runs, sweeps);
  if (!sweeps.empty() && request.report) {
    const std::string cmd = "/usr/bin/python3 '" + project_root() + "/supervisor/batch_plot.py' '" + root.string() +
                            "' --figure '" + request.figure + "' --x '" + sweeps.front().key + "'";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "hil batch: batch_plot.py failed on %s\n", root.c_str());
  }
  std::ifstream md(root / "batch.md");
  std::printf("\n%s", std::string(std::istreambuf_iterator<char>(md), {}).c_str());
  std::printf("results in %s (batch.csv, batch.md%s)\n", root.c_str(),
              !sweeps.empty() && request.report ? ", batch.png" : "");
  std::fflush(stdout);
  if (stopped) return 1;
  return failed == 0 ? 0 : 1;
}

}  // namespace hil::supervisor
