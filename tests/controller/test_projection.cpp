// The range-space projector R = J (JᵀJ)⁻¹ Jᵀ (R_m of Saied et al. eq. 38/41, R_H of
// Escorcia-Hernández et al. eq. 55) on test matrices and on the real models.
#include "hil/controller/filters.hpp"
#include "linear_test_robot.hpp"

#include <gtest/gtest.h>

#include <random>

namespace hil::controller {
namespace {

void expect_projector_properties(const InverseJacobian& J, const std::string& what) {
  ActuatorMatrix R;
  range_projector(J, R);
  const Eigen::Index n = J.rows();
  EXPECT_LT((R * R - R).norm(), 1e-10) << what << ": idempotent";
  EXPECT_LT((R - R.transpose()).norm(), 1e-10) << what << ": symmetric (orthogonal projector)";
  EXPECT_LT((R * J - J).norm(), 1e-10 * J.norm()) << what << ": leaves the range of J alone";
  EXPECT_NEAR(R.trace(), static_cast<double>(J.cols()), 1e-9) << what << ": rank = dof";
  // Antagonistic forces (Jᵀ f = 0) vanish; whatever comes out produces the same wrench.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(J.transpose()), Eigen::ComputeFullV);
  for (Eigen::Index k = J.cols(); k < n; ++k) {
    const Eigen::VectorXd f = svd.matrixV().col(k);
    ASSERT_LT((J.transpose() * f).norm(), 1e-9);
    EXPECT_LT((R * f).norm(), 1e-9) << what << ": null-space input gives no output";
  }
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  ActuatorVector f(n);
  for (Eigen::Index i = 0; i < n; ++i) f[i] = normal(rng);
  EXPECT_LT((J.transpose() * (R * f) - J.transpose() * f).norm(), 1e-9 * f.norm()) << what << ": same wrench";
  EXPECT_LE((R * f).norm(), f.norm() * (1.0 + 1e-12)) << what << ": never amplifies";
}

TEST(RangeProjector, FullRankTestMatrices) {
  std::mt19937 rng(42);
  std::normal_distribution<double> normal;
  for (const auto& [rows, cols] : {std::pair{3, 2}, std::pair{6, 5}, std::pair{8, 5}, std::pair{4, 3}}) {
    InverseJacobian J(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) J(i, j) = normal(rng);
    expect_projector_properties(J, std::to_string(rows) + "x" + std::to_string(cols));
    const Eigen::MatrixXd reference = testing::reference_projector(J);
    ActuatorMatrix R;
    range_projector(J, R);
    EXPECT_LT((R - reference).norm(), 1e-10);
  }
}

}  // namespace
}  // namespace hil::controller
