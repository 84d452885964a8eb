#include "boptgmm/domain/stability.h"

#include <iomanip>
#include <sstream>

#include <Eigen/Eigenvalues>

namespace boptgmm {

StabilityReport AnalyzeStability(const GmrPolicy& policy) {
  StabilityReport report;
  report.all_negative_definite = true;
  for (int k = 0; k < policy.num_components(); ++k) {
    const Eigen::MatrixXd& a = policy.RegressionMatrix(k);
    const Eigen::MatrixXd symmetric = a + a.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(symmetric, Eigen::EigenvaluesOnly);
    ComponentStability component;
    component.max_symmetric_eigenvalue = solver.eigenvalues().maxCoeff();
    component.negative_definite = component.max_symmetric_eigenvalue < 0.0;
    component.active = policy.ComponentWeight(k) > 0.0;
    if (component.active && !component.negative_definite) report.all_negative_definite = false;
    report.components.push_back(component);
  }
  return report;
}

std::string StabilityReport::Report() const {
  std::ostringstream out;
  out << "GMR stability (A_k + A_k^T negative definite for every component of positive weight): "
      << (all_negative_definite ? "yes" : "NO") << "\n";
  for (std::size_t k = 0; k < components.size(); ++k) {
    const ComponentStability& c = components[k];
    out << "  component " << k << ": max eigenvalue of A+A^T = " << std::setprecision(6)
        << c.max_symmetric_eigenvalue << " 1/s, "
        << (c.negative_definite ? "negative definite" : "NOT negative definite")
        << (c.active ? "" : " (weight 0, ignored)") << "\n";
  }
  return out.str();
}

}  // namespace boptgmm
