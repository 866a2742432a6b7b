#include "hil/supervisor/replay.hpp"

#include "control_loop.hpp"
#include "hil/controller/law.hpp"
#include "hil/dds/qos.hpp"
#include "hil/robots/robot.hpp"
#include "hil/supervisor/topic_record.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

namespace hil::supervisor {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The plan is handed to the loop this far ahead of the step, as hil-planner streams it.
constexpr double kPlanAheadS = 1.0;

// Recorded answers of one stream, by the step they answer.
struct Stream {
  std::string law;
  bool mixed_laws = false;
  std::vector<std::optional<wire::ActuatorValues>> by_step;
  void put(std::uint64_t k, const wire::ActuatorValues& f) {
    if (k >= by_step.size()) by_step.resize(k + 1);
    by_step[k] = f;
  }
  [[nodiscard]] const wire::ActuatorValues* at(std::uint64_t k) const {
    return k < by_step.size() && by_step[k] ? &*by_step[k] : nullptr;
  }
};

// Accumulates replayed − recorded for one stream.
struct Accumulator {
  CommandDifference d;
  std::vector<double> sum_sq, sum_sq_recorded;
  void add(const wire::ActuatorValues& replayed, const wire::ActuatorValues& recorded, double t, std::uint32_t line) {
    const auto n = static_cast<std::size_t>(replayed.size());
    if (sum_sq.empty()) {
      sum_sq.assign(n, 0.0);
      sum_sq_recorded.assign(n, 0.0);
      d.max_abs.assign(n, 0.0);
    }
    if (static_cast<std::size_t>(recorded.size()) != n) return;
    ++d.steps;
    for (std::size_t i = 0; i < n; ++i) {
      const auto e = static_cast<Eigen::Index>(i);
      const double diff = replayed[e] - recorded[e];
      sum_sq[i] += diff * diff;
      sum_sq_recorded[i] += recorded[e] * recorded[e];
      d.max_abs[i] = std::max(d.max_abs[i], std::abs(diff));
      if (std::abs(diff) > d.worst) {
        d.worst = std::abs(diff);
        d.worst_actuator = static_cast<int>(i);
        d.worst_time_s = t;
        d.worst_gcode_line = line;
      }
    }
  }
  CommandDifference done() {
    d.rms.clear();
    d.rms_recorded.clear();
    for (std::size_t i = 0; i < sum_sq.size(); ++i) {
      const double n = d.steps > 0 ? static_cast<double>(d.steps) : 1.0;
      d.rms.push_back(std::sqrt(sum_sq[i] / n));
      d.rms_recorded.push_back(std::sqrt(sum_sq_recorded[i] / n));
    }
    return d;
  }
};

std::string record_path(const std::string& run) {
  if (fs::is_directory(run)) return (fs::path(run) / kRecordFile).string();
  return run;
}

}  // namespace

ReplayResult replay(const ReplayRequest& request) {
  const std::string path = record_path(request.run);
  const RecordReader record(path);
  ReplayResult result;
  result.robot = record.layout().robot;
  result.law = request.law;

  // The gains: given, else those of a recorded controller that ran this law.
  result.gains = request.gains;
  if (result.gains.empty()) {
    const json controllers = json::parse(record.meta("controllers"), nullptr, false);
    if (controllers.is_array()) {
      for (const auto& c : controllers) {
        if (c.value("law", std::string()) == request.law) {
          result.gains = c.value("gains", std::string());
          break;
        }
      }
    }
  }
  const std::unique_ptr<robots::Robot> nominal = robots::make_robot(result.robot);
  const robots::RobotInfo& info = nominal->info();
  result.actuator_names = info.actuator_names;
  const std::unique_ptr<controller::ControlLaw> law =
      controller::make_law(result.robot, request.law, result.gains, *nominal);
  const std::string name = "replay";
  controller::ControlLoop loop(*law, name, 1);

  // What the run recorded: every controller's answers, and which of them the plant applied.
  std::map<std::string, Stream> by_controller;
  record.each_command([&](const wire::TorqueCommand& c, double) {
    if (c.answers_sequence == wire::kAnswersNothing) return;  // a presence, not an answer
    Stream& s = by_controller[c.controller_id];
    if (s.law.empty()) s.law = c.law;
    if (s.law != c.law) s.mixed_laws = true;
    s.put(c.answers_sequence, c.forces);
  });
  Stream applied;
  record.each_truth([&](const wire::PlantTruth& t) {
    if ((t.flags & wire::kFlagCommandHeld) != 0 || (t.flags & wire::kFlagSafeStop) != 0) return;
    const auto it = by_controller.find(t.applied_owner);
    if (it == by_controller.end()) return;
    const wire::ActuatorValues* f = it->second.at(t.applied_answer);
    if (f == nullptr || applied.at(t.applied_answer) != nullptr) return;
    applied.put(t.applied_answer, *f);
    if (applied.law.empty()) applied.law = it->second.law;
    if (applied.law != it->second.law) applied.mixed_laws = true;
  });

  // The plan, with the G-code line of every sample for the report.
  std::vector<wire::TrajectoryChunk> chunks;
  std::vector<std::uint32_t> gcode_line;
  record.each_chunk([&](const wire::TrajectoryChunk& c) {
    for (std::size_t i = 0; i < c.samples.size(); ++i) {
      const std::uint64_t k = c.first_sample + i;
      if (k >= gcode_line.size()) gcode_line.resize(k + 1, 0);
      gcode_line[k] = c.samples[i].gcode_line;
    }
    chunks.push_back(c);
  });
  if (chunks.empty()) throw RecordError(path + ": table plan is empty: the run recorded no trajectory");
  controller::ReferenceBuffer references(
      static_cast<std::size_t>(dds::profiles::trajectory().depth) * wire::kMaxChunkSamples, info.actuators, info.dof);
  const auto ahead = static_cast<std::uint64_t>(std::ceil(kPlanAheadS / chunks.front().step));
  std::size_t next_chunk = 0;
  std::uint64_t handed_out = 0;

  Accumulator against_applied;
  against_applied.d.against = "applied";
  against_applied.d.recorded_law = applied.mixed_laws ? "" : applied.law;
  std::map<std::string, Accumulator> against_controller;
  for (const auto& [n, s] : by_controller) {
    against_controller[n].d.against = n;
    against_controller[n].d.recorded_law = s.mixed_laws ? "" : s.law;
  }

  std::ofstream csv;
  if (!request.out.empty()) {
    fs::create_directories(request.out);
    csv.open(fs::path(request.out) / "replay.csv");
    if (!csv) throw RecordError("cannot write " + (fs::path(request.out) / "replay.csv").string());
    csv.precision(17);
    csv << "k,t,gcode_line";
    for (const auto& a : info.actuator_names) csv << ",replayed_" << a;
    for (const auto& a : info.actuator_names) csv << ",applied_" << a;
    csv << "\n";
  }

  wire::JointState as_owner;
  record.each_joint_state([&](const wire::JointState& js) {
    const std::uint64_t k = js.sequence_number;
    while (next_chunk < chunks.size() && handed_out < k + ahead) {
      references.insert(chunks[next_chunk]);
      handed_out = chunks[next_chunk].first_sample + chunks[next_chunk].samples.size();
      ++next_chunk;
    }
    const controller::Reference* reference = references.find(k);
    if (reference == nullptr) {
      ++result.refused;
      return;
    }
    // Open loop, as the owner: the law's own answer to every sample, never a standby's tracking
    // of what another controller applied.
    as_owner = js;
    as_owner.applied_owner = name;
    if (!loop.answer(as_owner, *reference)) {
      ++result.refused;
      return;
    }
    references.advance_to(k);
    ++result.joint_states;
    const wire::ActuatorValues& mine = loop.command().forces;
    const std::uint32_t line = k < gcode_line.size() ? gcode_line[k] : 0;
    const wire::ActuatorValues* a = applied.at(k);
    if (a != nullptr) against_applied.add(mine, *a, js.sim_time, line);
    for (auto& [n, acc] : against_controller) {
      if (const auto* r = by_controller[n].at(k)) acc.add(mine, *r, js.sim_time, line);
    }
    if (csv.is_open()) {
      csv << k << "," << js.sim_time << "," << line;
      for (Eigen::Index i = 0; i < mine.size(); ++i) csv << "," << mine[i];
      for (Eigen::Index i = 0; i < mine.size(); ++i) {
        csv << ",";
        if (a != nullptr && i < a->size()) csv << (*a)[i];
      }
      csv << "\n";
    }
  });
  result.differences.push_back(against_applied.done());
  for (auto& [n, acc] : against_controller) result.differences.push_back(acc.done());

  if (!request.out.empty()) {
    json j;
    j["record"] = path;
    j["robot"] = result.robot;
    j["law"] = result.law;
    j["gains"] = result.gains;
    j["joint_states"] = result.joint_states;
    j["refused"] = result.refused;
    j["actuators"] = result.actuator_names;
    for (const auto& d : result.differences) {
      j["differences"].push_back({{"against", d.against},
                                  {"recorded_law", d.recorded_law},
                                  {"steps", d.steps},
                                  {"rms", d.rms},
                                  {"max_abs", d.max_abs},
                                  {"rms_recorded", d.rms_recorded},
                                  {"worst", d.worst},
                                  {"worst_actuator", d.worst_actuator},
                                  {"worst_time_s", d.worst_time_s},
                                  {"worst_gcode_line", d.worst_gcode_line}});
    }
    std::ofstream(fs::path(request.out) / "replay.json") << j.dump(2) << "\n";
  }
  return result;
}

int print_replay(const ReplayRequest& request, const ReplayResult& r) {
  std::printf("hil replay: %s on %s, %llu joint states answered open loop", r.law.c_str(),
              record_path(request.run).c_str(), static_cast<unsigned long long>(r.joint_states));
  if (r.refused > 0) std::printf(" (%llu refused)", static_cast<unsigned long long>(r.refused));
  std::printf("\n  gains: %s\n", r.gains.empty() ? "the shipped file" : r.gains.c_str());
  std::printf("  replayed minus recorded commands (N or N*m), per actuator:\n");
  std::printf("  %-18s %-11s %8s  %-9s", "against", "its law", "steps", "");
  for (const auto& a : r.actuator_names) std::printf(" %11s", a.c_str());
  std::printf("\n");
  for (const auto& d : r.differences) {
    const auto row = [&](const char* what, const std::vector<double>& v, bool first) {
      if (first) {
        std::printf("  %-18s %-11s %8llu  %-9s", d.against.c_str(), d.recorded_law.empty() ? "(mixed)" : d.recorded_law.c_str(),
                    static_cast<unsigned long long>(d.steps), what);
      } else {
        std::printf("  %-18s %-11s %8s  %-9s", "", "", "", what);
      }
      for (double x : v) std::printf(" %11.4g", x);
      std::printf("\n");
    };
    row("RMS diff", d.rms, true);
    row("max |diff|", d.max_abs, false);
    row("RMS cmd", d.rms_recorded, false);
    if (d.worst_actuator >= 0 && d.worst > 0) {
      std::printf("  %-18s largest: %.4g on %s at t = %.4f s (G-code line %u)\n", "", d.worst,
                  r.actuator_names[static_cast<std::size_t>(d.worst_actuator)].c_str(), d.worst_time_s,
                  d.worst_gcode_line);
    } else if (d.steps > 0) {
      std::printf("  %-18s identical at every step\n", "");
    }
  }
  if (!request.out.empty()) std::printf("  written: %s/replay.json, replay.csv\n", request.out.c_str());
  if (request.tolerance && !r.differences.empty()) {
    const auto& applied = r.differences.front();
    if (applied.steps == 0) {
      std::printf("hil replay: FAILED: no applied command to compare with\n");
      return 1;
    }
    if (applied.worst > *request.tolerance) {
      std::printf("hil replay: FAILED: the commands differ by up to %.4g, above the tolerance %.4g\n", applied.worst,
                  *request.tolerance);
      return 1;
    }
    std::printf("hil replay: within the tolerance %.4g\n", *request.tolerance);
  }
  return 0;
}

}  // namespace hil::supervisor
