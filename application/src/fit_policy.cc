#include "boptgmm/application/fit_policy.h"

#include <utility>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {

FitPolicyResult FitPolicy::Run(const FitPolicyOptions& options, Provenance provenance) {
  // Reject bad settings before touching any file.
  std::string why;
  if (!options.IsValid(&why)) throw InvalidArgument("FitPolicy: " + why);

  const std::vector<Demonstration> demonstrations = demos_.Load();
  const Eigen::MatrixXd rows = BuildTrainingRows(demonstrations, options.training_rows);
  if (rows.rows() < options.em.num_components) {
    throw InvalidArgument("FitPolicy: " + demos_.Describe() + " gives " +
                          std::to_string(rows.rows()) + " training rows, fewer than the " +
                          std::to_string(options.em.num_components) +
                          " components requested; lower the number of components");
  }
  const int state_dim = static_cast<int>(demonstrations.front().positions.cols());

  RandomEngine rng(options.seed);
  EmResult fit = [&] {
    try {
      return FitGmm(rows, state_dim, options.em, rng);
    } catch (const NumericalError& e) {
      // EM knows rows, not files: say which demonstrations were degenerate.
      throw NumericalError(demos_.Describe() + ": " + e.what());
    }
  }();

  provenance.demo_file = demos_.Describe();
  provenance.seed = options.seed;
  PolicyDocument document{
      .gmm = std::move(fit.gmm),
      .fit = FitRecord{.options = options.em,
                       .training_rows = options.training_rows,
                       .summary = std::move(fit.summary),
                       .num_demonstrations = static_cast<int>(demonstrations.size()),
                       .num_samples = static_cast<int>(rows.rows())},
      .provenance = std::move(provenance),
  };
  store_.Save(document);
  return FitPolicyResult{std::move(document)};
}

}  // namespace boptgmm
