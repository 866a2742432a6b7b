#include "hil/supervisor/paper_comparison.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>

namespace hil::supervisor {

namespace {

using nlohmann::json;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Our value(s) of one criterion, from summary.json; empty when it lacks them.
using Reader = std::function<std::vector<double>(const json& summary, double gear_ratio)>;

std::vector<double> number_at(const json& object, const char* key, double scale) {
  if (!object.is_object() || !object.contains(key) || !object.at(key).is_number()) return {};
  return {object.at(key).get<double>() * scale};
}

Reader from_encoders(const char* key, double scale) {
  return [=](const json& s, double) {
    return s.contains("measured_from_encoders") ? number_at(s.at("measured_from_encoders"), key, scale)
                                                : std::vector<double>{};
  };
}

// The diagnostics of the controller whose commands were applied longest (the run's law).
const json* owner_diagnostics(const json& s) {
  if (!s.contains("diagnostics") || !s.at("diagnostics").is_object()) return nullptr;
  const json* best = nullptr;
  for (const auto& [name, d] : s.at("diagnostics").items()) {
    if (best == nullptr || d.value("steps_applied", 0ULL) > best->value("steps_applied", 0ULL)) best = &d;
  }
  return best;
}

// The lowest minimum (`peak` false) or highest maximum of the internals named PREFIX<i>.
Reader gain_extreme(std::string prefix, bool peak, bool motor_side) {
  return [=](const json& s, double gear_ratio) -> std::vector<double> {
    const json* d = owner_diagnostics(s);
    if (d == nullptr || !d->contains("range")) return {};
    std::optional<double> v;
    for (const auto& [name, r] : d->at("range").items()) {
      if (name.rfind(prefix, 0) != 0 || name.size() == prefix.size()) continue;
      const double x = r.at(peak ? "max" : "min").get<double>();
      v = v ? (peak ? std::max(*v, x) : std::min(*v, x)) : x;
    }
    if (!v) return {};
    // Inverse of the gains files' reflection K_joint = (K_motor + 1)·r² − 1.
    return {motor_side ? (*v + 1.0) / (gear_ratio * gear_ratio) - 1.0 : *v};
  };
}

// The range of the commands applied to actuators `first` and `first + 1` (a motor pair).
Reader command_pair(std::size_t first) {
  return [=](const json& s, double) -> std::vector<double> {
    const json* d = owner_diagnostics(s);
    if (d == nullptr || !d->contains("command_range") || d->at("command_range").size() < first + 2) return {};
    const json& c = d->at("command_range");
    return {std::min(c[first]["min"].get<double>(), c[first + 1]["min"].get<double>()),
            std::max(c[first]["max"].get<double>(), c[first + 1]["max"].get<double>())};
  };
}

struct Criterion {
  PaperCriterion paper;
  Reader ours;
};

const std::vector<Criterion>& criteria(const std::string& robot) {
  static const std::vector<Criterion> arrow{
      {{"rmse_cartesian_m", "Cartesian RMSE, eq. 55 (m)", true, false}, from_encoders("rmse_cartesian_m", 1.0)},
      {{"rmse_rotational_deg", "rotational RMSE, eq. 56 (deg)", true, false}, from_encoders("rmse_rotational_deg", 1.0)},
      {{"rmse_joint_m", "joint RMSE, eq. 57 (m)", true, false}, from_encoders("rmse_joint", 1.0)},
  };
  static const std::vector<Criterion> spider4{
      {{"rmse_joint_deg", "joint RMSE, eq. 58 (deg)", true, false}, from_encoders("rmse_joint", kRadToDeg)},
      {{"rmse_cartesian_cm", "Cartesian RMSE, eq. 57 (cm)", false, false}, from_encoders("rmse_cartesian_m", 100.0)},
      {{"mse_joint_deg", "joint MSE, eq. 60 (deg)", false, false}, from_encoders("mse_joint", kRadToDeg)},
      {{"mse_cartesian_cm", "Cartesian MSE, eq. 59 (cm)", false, false}, from_encoders("mse_cartesian_m", 100.0)},
      {{"task_time_s", "task time (s)", false, false},
       [](const json& s, double) { return number_at(s, "duration_s", 1.0); }},
      {{"ks_floor", "K_s floor, Table II scale", false, false}, gain_extreme("Ks", false, true)},
      {{"ks_peak", "K_s peak, Table II scale", false, false}, gain_extreme("Ks", true, true)},
      {{"lambda2_floor", "Lambda2 floor", false, false}, gain_extreme("Lambda2_", false, false)},
      {{"lambda2_peak", "Lambda2 peak", false, false}, gain_extreme("Lambda2_", true, false)},
      {{"torque_motors_1_2_nm", "torque, motors 1-2 (N.m)", false, true}, command_pair(0)},
      {{"torque_motors_3_4_nm", "torque, motors 3-4 (N.m)", false, true}, command_pair(2)},
  };
  return robot == "arrow" ? arrow : spider4;
}

std::string format_values(const std::vector<double>& v) {
  if (v.size() == 2) return fmt::format("{:.4g}..{:.4g}", v[0], v[1]);
  return fmt::format("{:.4g}", v.at(0));
}

std::string ratio_text(const std::vector<double>& ours, const std::vector<double>& paper) {
  if (ours.size() != paper.size()) return "-";
  std::string out;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    if (i > 0) out += "..";
    out += paper[i] == 0.0 ? std::string("-") : fmt::format("{:.2f}", ours[i] / paper[i]);
  }
  return out;
}

}  // namespace

const std::vector<PaperCriterion>& paper_criteria(const std::string& robot) {
  static const auto list = [](const std::vector<Criterion>& c) {
    std::vector<PaperCriterion> out;
    for (const auto& x : c) out.push_back(x.paper);
    return out;
  };
  static const std::vector<PaperCriterion> arrow = list(criteria("arrow")), spider4 = list(criteria("spider4"));
  return robot == "arrow" ? arrow : spider4;
}

std::vector<ComparisonRow> compare_with_paper(const std::string& robot, const std::map<std::string, std::vector<double>>& paper,
                                              const json& summary, double gear_ratio) {
  std::vector<ComparisonRow> rows;
  for (const auto& c : criteria(robot)) {
    const auto it = paper.find(c.paper.key);
    if (it == paper.end()) continue;
    ComparisonRow row;
    row.key = c.paper.key;
    row.criterion = c.paper.what;
    row.paper_values = it->second;
    row.paper = format_values(it->second);
    row.ours_values = c.ours(summary, gear_ratio);
    row.ours = row.ours_values.empty() ? "(not in summary)" : format_values(row.ours_values);
    row.ratio = row.ours_values.empty() ? "-" : ratio_text(row.ours_values, row.paper_values);
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace hil::supervisor
