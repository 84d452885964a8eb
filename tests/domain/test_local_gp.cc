#include <cmath>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/local_gp.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

double Smooth(const Eigen::VectorXd& u) {
  return std::sin(3.0 * u[0]) + (u[1] - 0.4) * (u[1] - 0.4);
}

TEST_CASE("The local GP interpolates a smooth function", "[domain][optimizer]") {
  RandomEngine rng(3);
  Eigen::MatrixXd x(40, 2);
  Eigen::VectorXd y(40);
  for (int i = 0; i < 40; ++i) {
    x(i, 0) = UniformUnit(rng);
    x(i, 1) = UniformUnit(rng);
    y[i] = Smooth(x.row(i).transpose());
  }
  const LocalGp gp = LocalGp::Fit(x, y, LocalGpOptions{});
  CHECK(gp.noise_variance() == 1e-6);  // noise-free data picks the smallest noise
  CHECK(gp.best_mean() == Approx(y.minCoeff()).margin(1e-3));

  Eigen::MatrixXd test(200, 2);
  for (int i = 0; i < 200; ++i) {
    test(i, 0) = 0.1 + 0.8 * UniformUnit(rng);
    test(i, 1) = 0.1 + 0.8 * UniformUnit(rng);
  }
  Eigen::VectorXd mean;
  Eigen::VectorXd stddev;
  gp.Predict(test, &mean, &stddev);
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) worst = std::max(worst, std::abs(mean[i] - Smooth(test.row(i).transpose())));
  CHECK(worst < 0.02);  // the function spans about 1.3

  // Uncertainty is small at the data and grows away from it.
  Eigen::VectorXd at_data_mean;
  Eigen::VectorXd at_data_stddev;
  gp.Predict(x.topRows(5), &at_data_mean, &at_data_stddev);
  Eigen::MatrixXd far(1, 2);
  far << 3.0, 3.0;
  Eigen::VectorXd far_mean;
  Eigen::VectorXd far_stddev;
  gp.Predict(far, &far_mean, &far_stddev);
  CHECK(at_data_stddev.maxCoeff() < 0.01);
  CHECK(far_stddev[0] > 0.3);
  CHECK(far_mean[0] == Approx(y.mean()).margin(0.05));  // reverts to the prior mean
}

TEST_CASE("The local GP picks a large noise for noisy data and rejects bad input",
          "[domain][optimizer]") {
  RandomEngine rng(8);
  Eigen::MatrixXd x(60, 3);
  Eigen::VectorXd y(60);
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 3; ++j) x(i, j) = UniformUnit(rng);
    y[i] = 0.1 * x(i, 0) + StandardNormal(rng);  // noise dominates
  }
  const LocalGp gp = LocalGp::Fit(x, y, LocalGpOptions{});
  // Either as noise or as a very short lengthscale (the two explain white
  // noise equally well), the GP must not chase the draws between the data.
  Eigen::MatrixXd fresh(100, 3);
  for (int i = 0; i < 100; ++i) {
    for (int j = 0; j < 3; ++j) fresh(i, j) = UniformUnit(rng);
  }
  Eigen::VectorXd fresh_mean;
  Eigen::VectorXd fresh_stddev;
  gp.Predict(fresh, &fresh_mean, &fresh_stddev);
  const double data_spread = std::sqrt((y.array() - y.mean()).square().mean());
  const double prediction_spread =
      std::sqrt((fresh_mean.array() - fresh_mean.mean()).square().mean());
  CHECK(prediction_spread < 0.3 * data_spread);
  CHECK(fresh_stddev.minCoeff() > 0.5 * data_spread);

  CHECK_THROWS_AS(LocalGp::Fit(Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), LocalGpOptions{}),
                  InvalidArgument);
  CHECK_THROWS_AS(LocalGp::Fit(x, y.head(10), LocalGpOptions{}), InvalidArgument);
  LocalGpOptions bad;
  bad.lengthscales = {};
  CHECK_THROWS_AS(LocalGp::Fit(x, y, bad), InvalidArgument);
  Eigen::VectorXd nan_y = y;
  nan_y[3] = std::nan("");
  CHECK_THROWS_AS(LocalGp::Fit(x, nan_y, LocalGpOptions{}), InvalidArgument);
  Eigen::VectorXd mean;
  Eigen::VectorXd stddev;
  CHECK_THROWS_AS(gp.Predict(Eigen::MatrixXd::Zero(2, 4), &mean, &stddev), InvalidArgument);
}

}  // namespace
}  // namespace boptgmm
