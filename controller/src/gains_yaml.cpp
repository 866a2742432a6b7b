// Gain files: controller/gains/<robot>/<law>.yaml. Every error names the file, the field, the
// line and what was expected.
#include "hil/controller/arrow_pid.hpp"
#include "hil/controller/gains.hpp"
#include "hil/controller/spider4_laws.hpp"

#include "hil/yaml/strict.hpp"


namespace hil::controller {

namespace {

// A number for all of a group's actuators, or a list with one per actuator.
void gain(yaml::Map& group, const std::string& key, const std::vector<int>& idx, ActuatorVector& out) {
  const yaml::Value v = group[key];
  const std::string expected = "a number or a list of " + std::to_string(idx.size()) + " numbers";
  if (!v) v.fail("missing (expected " + expected + ")");
  if (v.is_scalar()) {
    const double g = v.number();
    for (int i : idx) out[i] = g;
    return;
  }
  if (!v.is_sequence()) v.fail("expected " + expected);
  const std::vector<double> each = v.numbers(idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) out[idx[k]] = each[k];
}

// The actuator indices of a group, each in [0, n) and not already taken by another group.
std::vector<int> actuators(yaml::Map& group, const robots::RobotInfo& info, std::vector<bool>& taken) {
  const yaml::Value list = group["actuators"];
  if (!list || !list.is_sequence() || list.size() == 0) list.fail("expected a non-empty list of actuator indices");
  std::vector<int> out;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const yaml::Value item = list.item(k);
    const int idx = static_cast<int>(item.integer(0, info.actuators - 1));
    if (taken[static_cast<std::size_t>(idx)]) {
      item.fail("expected each actuator in one group only (" + std::to_string(idx) + " repeats)");
    }
    taken[static_cast<std::size_t>(idx)] = true;
    out.push_back(idx);
  }
  return out;
}

void header(yaml::Map& root, const robots::RobotInfo& info, std::string_view law) {
  const yaml::Value robot = root["robot"];
  if (robot.text() != info.name) robot.fail("expected '" + info.name + "'");
  const yaml::Value name = root["law"];
  if (name.text() != law) name.fail("expected '" + std::string(law) + "'");
}

// An optional number: the law's own default when the file does not set it.
double optional_number(yaml::Map& map, const std::string& key, double fallback) {
  const yaml::Value v = map[key];
  return v ? v.number() : fallback;
}

void require_all_assigned(yaml::Map& root, const std::vector<bool>& taken, const robots::RobotInfo& info) {
  for (std::size_t i = 0; i < taken.size(); ++i) {
    if (!taken[i]) {
      root["actuators"].fail("expected every actuator in a group (" + info.actuator_names[i] + ", index " +
                             std::to_string(i) + ", is in none)");
    }
  }
}

ArrowPidGains read_arrow_pid_gains(const std::string& file, std::string_view law_name, const robots::RobotInfo& info) {
  const yaml::Document doc = yaml::Document::load_file(file, "gains file");
  yaml::Map root = doc.root().map("a mapping of fields at the top level");
  root.only({"robot", "law", "sample_period_s", "velocity_filter_cutoff_hz", "k_awp_reading", "groups"});
  header(root, info, law_name);
  ArrowPidGains g;
  if (const yaml::Value reading = root["k_awp_reading"]) {
    const std::string text = reading.text();
    if (text == "per_sample") {
      g.k_awp_reading = ArrowPidGains::AntiWindupReading::per_sample;
    } else if (text != "through_integral_gain") {
      reading.fail("expected 'per_sample' or 'through_integral_gain' (eq. 45 as printed), got '" + text + "'");
    }
  }
  g.feedforward = law_name == "pidff";
  g.sample_period_s = optional_number(root, "sample_period_s", 0.0);
  g.velocity_filter_cutoff_hz = optional_number(root, "velocity_filter_cutoff_hz", 0.0);
  const int n = info.actuators;
  for (ActuatorVector* v : {&g.kp, &g.ki, &g.kd, &g.k_awp}) v->setZero(n);
  yaml::Map groups = root["groups"].map();
  std::vector<bool> taken(static_cast<std::size_t>(n), false);
  for (auto& [name, value] : groups.entries()) {
    yaml::Map group = value.map("a mapping with actuators, kp, ki, kd, k_awp");
    group.only({"actuators", "kp", "ki", "kd", "k_awp"});
    const std::vector<int> idx = actuators(group, info, taken);
    gain(group, "kp", idx, g.kp);
    gain(group, "ki", idx, g.ki);
    gain(group, "kd", idx, g.kd);
    gain(group, "k_awp", idx, g.k_awp);
  }
  require_all_assigned(root, taken, info);
  return g;
}

Spider4Gains read_spider4_gains(const std::string& file, std::string_view law_name, const robots::RobotInfo& info) {
  const yaml::Document doc = yaml::Document::load_file(file, "gains file");
  yaml::Map root = doc.root().map("a mapping of fields at the top level");
  root.only({"robot", "law", "sample_period_s", "velocity_filter_cutoff_hz", "positioning", "wrist"});
  header(root, info, law_name);
  Spider4Gains g;
  g.feedback = law_name.starts_with("rise") ? Spider4Feedback::rise : Spider4Feedback::pid;
  g.feedforward = law_name.find("ff") != std::string_view::npos;
  g.adaptive = law_name == "rise_ff_ag";
  g.sample_period_s = optional_number(root, "sample_period_s", 0.0);
  g.velocity_filter_cutoff_hz = optional_number(root, "velocity_filter_cutoff_hz", 0.0);
  const int n = info.actuators;
  for (ActuatorVector* v : {&g.kp, &g.ki, &g.kd, &g.lambda1, &g.beta, &g.ks_bar, &g.ks_min, &g.lambda2_bar,
                            &g.lambda2_min, &g.wrist_kp, &g.wrist_kd}) {
    v->setZero(n);
  }
  std::vector<bool> taken(static_cast<std::size_t>(n), false);

  yaml::Map pos = root["positioning"].map();
  const std::vector<int> p = actuators(pos, info, taken);
  for (int i : p) g.positioning[static_cast<std::size_t>(i)] = true;
  if (g.feedback == Spider4Feedback::pid) {
    pos.only({"actuators", "kp", "ki", "kd"});
    gain(pos, "kp", p, g.kp);
    gain(pos, "ki", p, g.ki);
    gain(pos, "kd", p, g.kd);
  } else if (!g.adaptive) {
    pos.only({"actuators", "lambda1", "lambda2", "ks", "beta"});
    gain(pos, "lambda1", p, g.lambda1);
    gain(pos, "lambda2", p, g.lambda2_min);
    gain(pos, "ks", p, g.ks_min);
    gain(pos, "beta", p, g.beta);
  } else {
    pos.only({"actuators", "lambda1", "lambda2_bar", "ks_bar", "beta", "k2", "k3"});
    gain(pos, "lambda1", p, g.lambda1);
    gain(pos, "lambda2_bar", p, g.lambda2_bar);
    gain(pos, "ks_bar", p, g.ks_bar);
    gain(pos, "beta", p, g.beta);
    gain(pos, "k2", p, g.ks_min);
    gain(pos, "k3", p, g.lambda2_min);
  }

  yaml::Map wrist = root["wrist"].map();
  wrist.only({"actuators", "kp", "kd", "transfer_time_constant_s"});
  const std::vector<int> w = actuators(wrist, info, taken);
  gain(wrist, "kp", w, g.wrist_kp);
  gain(wrist, "kd", w, g.wrist_kd);
  g.transfer_time_constant_s = optional_number(wrist, "transfer_time_constant_s", g.transfer_time_constant_s);
  require_all_assigned(root, taken, info);
  return g;
}

}  // namespace

ArrowPidGains load_arrow_pid_gains(const std::string& file, std::string_view law_name, const robots::RobotInfo& info) {
  const ArrowPidGains g = yaml::rethrow_as<GainsError>([&] { return read_arrow_pid_gains(file, law_name, info); });
  validate(g, info, file);
  return g;
}

Spider4Gains load_spider4_gains(const std::string& file, std::string_view law_name, const robots::RobotInfo& info) {
  const Spider4Gains g = yaml::rethrow_as<GainsError>([&] { return read_spider4_gains(file, law_name, info); });
  validate(g, info, file);
  return g;
}

}  // namespace hil::controller
