// Gain files: controller/gains/<robot>/<law>.yaml. Every error names the file, the field, the
// line and what was expected.
#include "hil/controller/arrow_pid.hpp"
#include "hil/controller/gains.hpp"
#include "hil/controller/spider4_laws.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>

namespace hil::controller {

namespace {

class GainsFile {
 public:
  explicit GainsFile(std::string path) : path_(std::move(path)) {
    try {
      root_ = YAML::LoadFile(path_);
    } catch (const YAML::BadFile&) {
      throw GainsError(path_ + ": cannot read the gains file");
    } catch (const YAML::ParserException& e) {
      std::ostringstream os;
      os << path_ << ":" << e.mark.line + 1 << ": not valid YAML: " << e.msg;
      throw GainsError(os.str());
    }
    if (!root_.IsMap()) throw GainsError(path_ + ": expected a mapping of fields at the top level");
  }

  [[nodiscard]] const YAML::Node& root() const { return root_; }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& field, const std::string& expected) const {
    std::ostringstream os;
    os << path_;
    if (at.IsDefined() && at.Mark().line >= 0) os << ":" << at.Mark().line + 1;
    os << ": field '" << field << "': expected " << expected;
    throw GainsError(os.str());
  }

  void only_keys(const YAML::Node& map, const std::string& where, const std::set<std::string>& allowed) const {
    for (const auto& kv : map) {
      const std::string key = key_name(kv.first, where);
      if (!allowed.contains(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(kv.first, where.empty() ? key : where + "." + key, "one of the known fields (" + list + ")");
      }
    }
  }

  // A key that is a list or a mapping (`[a]: 1`) has no name: as<std::string>
  // would throw yaml-cpp's BadConversion, which names no file.
  [[nodiscard]] std::string key_name(const YAML::Node& key, const std::string& where) const {
    if (!key.IsScalar()) fail(key, where.empty() ? "<top>" : where, "keys that are plain names");
    return key.Scalar();
  }

  [[nodiscard]] YAML::Node map(const YAML::Node& parent, const std::string& key, const std::string& where) const {
    const YAML::Node n = parent[key];
    if (!n || !n.IsMap()) fail(n.IsDefined() ? n : parent, where, "a mapping");
    return n;
  }

  [[nodiscard]] std::string text(const YAML::Node& parent, const std::string& key) const {
    const YAML::Node n = parent[key];
    if (!n || !n.IsScalar()) fail(n.IsDefined() ? n : parent, key, "a string");
    return n.as<std::string>();
  }

  [[nodiscard]] double number(const YAML::Node& parent, const std::string& key, const std::string& where,
                              double fallback, bool required) const {
    const YAML::Node n = parent[key];
    if (!n) {
      if (required) fail(parent, where, "a number (missing)");
      return fallback;
    }
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) fail(n, where, "a finite number");
    return v;
  }

  // The actuator indices of a group, each in [0, n) and not already taken by another group.
  [[nodiscard]] std::vector<int> actuators(const YAML::Node& group, const std::string& where,
                                           const robots::RobotInfo& info, std::vector<bool>& taken) const {
    const YAML::Node n = group["actuators"];
    if (!n || !n.IsSequence() || n.size() == 0) fail(n.IsDefined() ? n : group, where + ".actuators",
                                                     "a non-empty list of actuator indices");
    std::vector<int> out;
    for (const auto& item : n) {
      int idx = -1;
      if (!item.IsScalar() || !YAML::convert<int>::decode(item, idx) || idx < 0 || idx >= info.actuators) {
        fail(item, where + ".actuators", "actuator indices in [0, " + std::to_string(info.actuators - 1) + "]");
      }
      if (taken[static_cast<size_t>(idx)]) {
        fail(item, where + ".actuators", "each actuator in one group only (" + std::to_string(idx) + " repeats)");
      }
      taken[static_cast<size_t>(idx)] = true;
      out.push_back(idx);
    }
    return out;
  }

  // A gain of a group: one number for all its actuators, or a list with one per actuator.
  void gain(const YAML::Node& group, const std::string& key, const std::string& where, const std::vector<int>& idx,
            ActuatorVector& out) const {
    const YAML::Node n = group[key];
    const std::string field = where + "." + key;
    if (!n) fail(group, field, "a number or a list of " + std::to_string(idx.size()) + " numbers (missing)");
    double v = 0.0;
    if (n.IsScalar()) {
      if (!YAML::convert<double>::decode(n, v) || !std::isfinite(v)) fail(n, field, "a finite number");
      for (int i : idx) out[i] = v;
      return;
    }
    if (!n.IsSequence() || n.size() != idx.size()) {
      fail(n, field, "a number or a list of " + std::to_string(idx.size()) + " numbers");
    }
    for (size_t k = 0; k < idx.size(); ++k) {
      if (!n[k].IsScalar() || !YAML::convert<double>::decode(n[k], v) || !std::isfinite(v)) {
        fail(n[k], field, "finite numbers");
      }
      out[idx[k]] = v;
    }
  }

  void header(const robots::RobotInfo& info, std::string_view law) const {
    if (text(root_, "robot") != info.name) fail(root_["robot"], "robot", "'" + info.name + "'");
    if (text(root_, "law") != law) fail(root_["law"], "law", "'" + std::string(law) + "'");
  }

  void require_all_assigned(const std::vector<bool>& taken, const robots::RobotInfo& info) const {
    for (size_t i = 0; i < taken.size(); ++i) {
      if (!taken[i]) {
        fail(root_, "actuators", "every actuator in a group (" + info.actuator_names[i] + ", index " +
                                     std::to_string(i) + ", is in none)");
      }
    }
  }

  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  YAML::Node root_;
};

}  // namespace

ArrowPidGains load_arrow_pid_gains(const std::string& file, std::string_view law_name, const robots::RobotInfo& info) {
  const GainsFile f(file);
  const YAML::Node& root = f.root();
  f.only_keys(root, "", {"robot", "law", "sample_period_s", "velocity_filter_cutoff_hz", "groups"});
  f.header(info, law_name);
  ArrowPidGains g;
  g.feedforward = law_name == "pidff";
  g.sample_period_s = f.number(root, "sample_period_s", "sample_period_s", 0.0, false);
  g.velocity_filter_cutoff_hz = f.number(root, "velocity_filter_cutoff_hz", "velocity_filter_cutoff_hz", 0.0, false);
  const int n = info.actuators;
  for (ActuatorVector* v : {&g.kp, &g.ki, &g.kd, &g.k_awp}) v->setZero(n);
  const YAML::Node groups = f.map(root, "groups", "groups");
  std::vector<bool> taken(static_cast<size_t>(n), false);
  for (const auto& kv : groups) {
    const std::string where = "groups." + f.key_name(kv.first, "groups");
    const YAML::Node& group = kv.second;
    if (!group.IsMap()) f.fail(group, where, "a mapping with actuators, kp, ki, kd, k_awp");
    f.only_keys(group, where, {"actuators", "kp", "ki", "kd", "k_awp"});
    const std::vector<int> idx = f.actuators(group, where, info, taken);
    f.gain(group, "kp", where, idx, g.kp);
    f.gain(group, "ki", where, idx, g.ki);
    f.gain(group, "kd", where, idx, g.kd);
    f.gain(group, "k_awp", where, idx, g.k_awp);
  }
  f.require_all_assigned(taken, info);
  validate(g, info, file);
  return g;
}

Spider4Gains load_spider4_gains(const std::string& file, std::string_view law_name, const robots::RobotInfo& info) {
  const GainsFile f(file);
  const YAML::Node& root = f.root();
  f.only_keys(root, "", {"robot", "law", "sample_period_s", "velocity_filter_cutoff_hz", "positioning", "wrist"});
  f.header(info, law_name);
  Spider4Gains g;
  g.feedback = law_name.starts_with("rise") ? Spider4Feedback::rise : Spider4Feedback::pid;
  g.feedforward = law_name.find("ff") != std::string_view::npos;
  g.adaptive = law_name == "rise_ff_ag";
  g.sample_period_s = f.number(root, "sample_period_s", "sample_period_s", 0.0, false);
  g.velocity_filter_cutoff_hz = f.number(root, "velocity_filter_cutoff_hz", "velocity_filter_cutoff_hz", 0.0, false);
  const int n = info.actuators;
  for (ActuatorVector* v : {&g.kp, &g.ki, &g.kd, &g.lambda1, &g.beta, &g.ks_bar, &g.ks_min, &g.lambda2_bar,
                            &g.lambda2_min, &g.wrist_kp, &g.wrist_kd}) {
    v->setZero(n);
  }
  std::vector<bool> taken(static_cast<size_t>(n), false);

  const YAML::Node pos = f.map(root, "positioning", "positioning");
  const std::vector<int> p = f.actuators(pos, "positioning", info, taken);
  for (int i : p) g.positioning[static_cast<size_t>(i)] = true;
  if (g.feedback == Spider4Feedback::pid) {
    f.only_keys(pos, "positioning", {"actuators", "kp", "ki", "kd"});
    f.gain(pos, "kp", "positioning", p, g.kp);
    f.gain(pos, "ki", "positioning", p, g.ki);
    f.gain(pos, "kd", "positioning", p, g.kd);
  } else if (!g.adaptive) {
    f.only_keys(pos, "positioning", {"actuators", "lambda1", "lambda2", "ks", "beta"});
    f.gain(pos, "lambda1", "positioning", p, g.lambda1);
    f.gain(pos, "lambda2", "positioning", p, g.lambda2_min);
    f.gain(pos, "ks", "positioning", p, g.ks_min);
    f.gain(pos, "beta", "positioning", p, g.beta);
  } else {
    f.only_keys(pos, "positioning", {"actuators", "lambda1", "lambda2_bar", "ks_bar", "beta", "k2", "k3"});
    f.gain(pos, "lambda1", "positioning", p, g.lambda1);
    f.gain(pos, "lambda2_bar", "positioning", p, g.lambda2_bar);
    f.gain(pos, "ks_bar", "positioning", p, g.ks_bar);
    f.gain(pos, "beta", "positioning", p, g.beta);
    f.gain(pos, "k2", "positioning", p, g.ks_min);
    f.gain(pos, "k3", "positioning", p, g.lambda2_min);
  }

  const YAML::Node wrist = f.map(root, "wrist", "wrist");
  f.only_keys(wrist, "wrist", {"actuators", "kp", "kd", "transfer_time_constant_s"});
  const std::vector<int> w = f.actuators(wrist, "wrist", info, taken);
  f.gain(wrist, "kp", "wrist", w, g.wrist_kp);
  f.gain(wrist, "kd", "wrist", w, g.wrist_kd);
  g.transfer_time_constant_s =
      f.number(wrist, "transfer_time_constant_s", "wrist.transfer_time_constant_s", g.transfer_time_constant_s, false);
  f.require_all_assigned(taken, info);
  validate(g, info, file);
  return g;
}

}  // namespace hil::controller
