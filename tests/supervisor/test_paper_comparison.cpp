// Our figures beside the papers' (paper_comparison.hpp) on a summary.json written here: which
// value each criterion reads, SPIDER4's K_s back in Table II's scale (the inverse of the gains
// files' reflection (K + 1)·22² − 1), motor-pair torque ranges, and the ratios.
#include "hil/supervisor/paper_comparison.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace hil::supervisor {
namespace {

using nlohmann::json;

// One row by criterion key, failing the test when absent.
const ComparisonRow& row(const std::vector<ComparisonRow>& rows, const std::string& key) {
  for (const auto& r : rows) {
    if (r.key == key) return r;
  }
  ADD_FAILURE() << "no row " << key;
  static const ComparisonRow none;
  return none;
}

json spider4_summary() {
  json s;
  s["duration_s"] = 65.0;
  s["rmse_joint"] = 1.0;  // the true-state figures: never the ones compared
  s["measured_from_encoders"] = {{"rmse_joint", std::numbers::pi / 180.0 * 0.002},
                                 {"rmse_cartesian_m", 0.0001},
                                 {"mse_joint", std::numbers::pi / 180.0 * 0.003},
                                 {"mse_cartesian_m", 0.0002}};
  // The run's law (most steps applied) and a controller that owned a few steps with wild values.
  s["diagnostics"]["ctl-main"] = {
      {"steps_applied", 1000},
      {"range",
       {{"Ks1", {{"min", 16455.0}, {"max", 17423.0}}},  // floor 33, peak (17423 + 1) / 484 − 1 = 35
        {"Ks2", {{"min", 16940.0}, {"max", 17907.0}}},  // 34 and 36 in Table II's scale
        {"Lambda2_1", {{"min", 1.0}, {"max", 3.5}}},
        {"Lambda2_2", {{"min", 1.2}, {"max", 4.5}}},
        {"eta1", {{"min", -9.0}, {"max", 9.0}}}}},
      {"command_range", json::array({{{"min", 80.0}, {"max", 300.0}}, {{"min", 90.0}, {"max", 340.0}},
                                     {{"min", -350.0}, {"max", -70.0}}, {{"min", -320.0}, {"max", -90.0}},
                                     {{"min", -1.0}, {"max", 1.0}}, {{"min", -4.0}, {"max", 4.0}}})}};
  s["diagnostics"]["ctl-brief"] = {{"steps_applied", 3},
                                   {"range", {{"Ks1", {{"min", 0.0}, {"max", 1e9}}}}},
                                   {"command_range", json::array({{{"min", -3000.0}, {"max", 3000.0}}})}};
  return s;
}

TEST(PaperComparison, Spider4ReadsTheEncodersFiguresTheOwnersGainsInTableIIScaleAndMotorPairs) {
  const std::map<std::string, std::vector<double>> paper{
      {"rmse_joint_deg", {0.004}},   {"rmse_cartesian_cm", {0.02}}, {"mse_joint_deg", {0.006}},
      {"mse_cartesian_cm", {0.04}},  {"task_time_s", {130}},        {"ks_floor", {33}},
      {"ks_peak", {36}},             {"lambda2_floor", {1}},        {"lambda2_peak", {4}},
      {"torque_motors_1_2_nm", {100, 270}}, {"torque_motors_3_4_nm", {-350, -100}}};
  const auto rows = compare_with_paper("spider4", paper, spider4_summary(), 22.0);
  ASSERT_EQ(rows.size(), paper.size());
  // In paper_criteria's order, not the map's.
  EXPECT_EQ(rows.front().key, "rmse_joint_deg");
  EXPECT_EQ(rows.back().key, "torque_motors_3_4_nm");
  const auto value = [&](const char* key) { return row(rows, key).ours_values.at(0); };
  EXPECT_NEAR(value("rmse_joint_deg"), 0.002, 1e-15);
  EXPECT_NEAR(value("rmse_cartesian_cm"), 0.01, 1e-15);
  EXPECT_NEAR(value("mse_joint_deg"), 0.003, 1e-15);
  EXPECT_NEAR(value("mse_cartesian_cm"), 0.02, 1e-15);
  EXPECT_EQ(value("task_time_s"), 65.0);
  EXPECT_NEAR(value("ks_floor"), 33.0, 1e-12);
  EXPECT_NEAR(value("ks_peak"), 36.0, 1e-12);  // Ks2's, the highest of the motors
  EXPECT_EQ(value("lambda2_floor"), 1.0);
  EXPECT_EQ(value("lambda2_peak"), 4.5);
  EXPECT_EQ(row(rows, "torque_motors_1_2_nm").ours_values, (std::vector<double>{80.0, 340.0}));
  EXPECT_EQ(row(rows, "torque_motors_3_4_nm").ours_values, (std::vector<double>{-350.0, -70.0}));
  EXPECT_EQ(row(rows, "rmse_joint_deg").ratio, "0.50");
  EXPECT_EQ(row(rows, "ks_peak").ratio, "1.00");
  EXPECT_EQ(row(rows, "torque_motors_1_2_nm").ratio, "0.80..1.26");
  EXPECT_EQ(row(rows, "torque_motors_1_2_nm").ours, "80..340");
  EXPECT_EQ(row(rows, "torque_motors_3_4_nm").paper, "-350..-100");
}

TEST(PaperComparison, OnlyThePapersCriteriaAreRowsAndWhatTheSummaryLacksSaysSo) {
  json s = spider4_summary();
  s.erase("diagnostics");
  const auto rows = compare_with_paper("spider4", {{"rmse_joint_deg", {0.0}}, {"ks_peak", {36}}}, s, 22.0);
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[0].ratio, "-");  // the paper's figure is 0
  EXPECT_EQ(rows[1].ours, "(not in summary)");
  EXPECT_TRUE(rows[1].ours_values.empty());
  EXPECT_EQ(rows[1].ratio, "-");
}

TEST(PaperComparison, ArrowComparesTable3FromTheEncoders) {
  json s;
  s["rmse_cartesian_m"] = 1.0;
  s["measured_from_encoders"] = {{"rmse_cartesian_m", 3.5e-6}, {"rmse_rotational_deg", 0.0085}, {"rmse_joint", 6.88e-6}};
  const auto rows = compare_with_paper(
      "arrow", {{"rmse_cartesian_m", {7.0e-6}}, {"rmse_rotational_deg", {0.017}}, {"rmse_joint_m", {6.88e-6}}}, s, 22.0);
  ASSERT_EQ(rows.size(), 3U);
  EXPECT_EQ(rows[0].ratio, "0.50");
  EXPECT_EQ(rows[1].ratio, "0.50");
  EXPECT_EQ(rows[2].ratio, "1.00");
  EXPECT_EQ(paper_criteria("arrow").size(), 3U);
  for (const auto& c : paper_criteria("arrow")) EXPECT_TRUE(c.required) << c.key;
}

}  // namespace
}  // namespace hil::supervisor
