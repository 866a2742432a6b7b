#pragma once
// Our figures beside the papers': every criterion a sets file gives for a run (the tables'
// RMSE and MSE rows, and what the papers' figures show: the task time, RISE FF AG's adaptive
// gains, the torque range per motor pair), ours read from the run's summary.json, with the
// ratio ours / paper. Error criteria are ours as the papers measured them, from the encoders
// through the nominal kinematics (summary.json's measured_from_encoders). Transport-free, for
// `hil reproduce` and its tests.

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

namespace hil::supervisor {

// A paper figure a sets file may give: a value, or a range [low, high] (a plot's extent).
struct PaperCriterion {
  const char* key;   // in sets.yaml's `paper:`
  const char* what;  // printed, with the paper's equation or figure
  bool required;     // every run of that robot must give it
  bool range;        // [low, high] rather than one value
};
// The criteria a row may carry, per robot ("arrow", "spider4"), in the order printed.
const std::vector<PaperCriterion>& paper_criteria(const std::string& robot);

struct ComparisonRow {
  std::string key;             // PaperCriterion::key
  std::string criterion;       // PaperCriterion::what
  std::string ours, paper;     // formatted in the paper's unit; ranges as "low..high"
  std::string ratio;           // ours / paper ("low..high" for ranges); "-" where the paper's is 0
  std::vector<double> ours_values, paper_values;  // the same, unformatted (1 or 2 each)
};

// The rows for one run: each criterion `paper` gives, in paper_criteria's order. `summary` is the
// run's summary.json. `gear_ratio` turns SPIDER4's joint-side K_s back into Table II's
// motor-side scale: the gains files reflect K through the gearhead as (K + 1)·r² − 1
// (controller/gains/spider4/). A figure summary.json lacks prints as "(not in summary)".
std::vector<ComparisonRow> compare_with_paper(const std::string& robot, const std::map<std::string, std::vector<double>>& paper,
                                              const nlohmann::json& summary, double gear_ratio);

}  // namespace hil::supervisor
