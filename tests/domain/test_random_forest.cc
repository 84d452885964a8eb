#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <Eigen/Core>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/random_forest.h"
#include "boptgmm/domain/random.h"
#include "support/allocation_counter.h"

namespace boptgmm {
namespace {

using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

Eigen::MatrixXd UniformMatrix(RandomEngine& rng, int rows, int cols) {
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) m(i, j) = UniformUnit(rng);
  }
  return m;
}

RandomForestOptions SingleExactTree() {
  RandomForestOptions options;
  options.num_trees = 1;
  options.bootstrap = false;
  options.log_y = false;
  return options;
}

// A plain recursive regression tree written from the definition (sort the
// node's samples per feature, try every midpoint, keep the first strictly
// best split; leaves where the node is pure or cannot be split), to check the
// presorted, partitioned implementation against. Candidates are compared
// by the between-child sum of squares, the first within 1e-10 winning ties.
class ReferenceTree {
 public:
  ReferenceTree(const Eigen::MatrixXd& x, const Eigen::VectorXd& y) : x_(x), y_(y) {
    std::vector<int> all(x.rows());
    std::iota(all.begin(), all.end(), 0);
    root_ = Grow(all);
  }

  double Predict(const Eigen::VectorXd& point) const {
    const Node* node = root_.get();
    while (node->left) node = point(node->feature) <= node->threshold ? node->left.get()
                                                                      : node->right.get();
    return node->value;
  }

 private:
  struct Node {
    int feature = -1;
    double threshold = 0.0;
    double value = 0.0;
    std::unique_ptr<Node> left;
    std::unique_ptr<Node> right;
  };

  std::unique_ptr<Node> Grow(const std::vector<int>& samples) {
    auto node = std::make_unique<Node>();
    double sum = 0.0;
    for (int i : samples) sum += y_(i);
    node->value = sum / samples.size();
    bool pure = true;
    for (int i : samples) pure = pure && y_(i) == y_(samples[0]);
    if (samples.size() < 2 || pure) return node;

    double best = -1.0;
    std::vector<int> best_left;
    std::vector<int> best_right;
    for (int f = 0; f < x_.cols(); ++f) {
      std::vector<int> order = samples;
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return x_(a, f) < x_(b, f); });
      for (std::size_t k = 1; k < order.size(); ++k) {
        const double lo = x_(order[k - 1], f);
        const double hi = x_(order[k], f);
        if (lo == hi) continue;
        double left_sum = 0.0;
        for (std::size_t j = 0; j < k; ++j) left_sum += y_(order[j]);
        const double nl = static_cast<double>(k);
        const double nr = static_cast<double>(order.size() - k);
        // Between-child sum of squares; ties within 1e-10 go to the first.
        const double centred = left_sum - nl * sum / samples.size();
        const double score = centred * centred * (nl + nr) / (nl * nr);
        if (score > best * (1.0 + 1e-10)) {
          best = score;
          node->feature = f;
          node->threshold = 0.5 * (lo + hi);
          best_left.assign(order.begin(), order.begin() + k);
          best_right.assign(order.begin() + k, order.end());
        }
      }
    }
    if (node->feature < 0) return node;
    node->left = Grow(best_left);
    node->right = Grow(best_right);
    return node;
  }

  const Eigen::MatrixXd& x_;
  const Eigen::VectorXd& y_;
  std::unique_ptr<Node> root_;
};

TEST_CASE("RandomForest matches a from-the-definition regression tree", "[domain][forest]") {
  RandomEngine rng(17);
  const int n = 60;
  const int d = 4;
  Eigen::MatrixXd x = UniformMatrix(rng, n, d);
  // Repeated rows and repeated coordinate values exercise the tie handling.
  for (int i = 0; i < 6; ++i) x.row(n - 1 - i) = x.row(i);
  for (int i = 6; i < 20; ++i) x(i, 2) = x(0, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y(i) = std::sin(6.0 * x(i, 0)) + x(i, 1) * x(i, 3) + 0.1 * i;

  const ReferenceTree reference(x, y);
  const RandomForest forest = RandomForest::Fit(x, y, SingleExactTree(), rng);
  const Eigen::MatrixXd queries = UniformMatrix(rng, 500, d);
  for (int i = 0; i < queries.rows(); ++i) {
    const Eigen::VectorXd q = queries.row(i).transpose();
    INFO("query " << i);
    CHECK_THAT(forest.Predict(q).mean, WithinAbs(reference.Predict(q), 1e-12));
  }
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd q = x.row(i).transpose();
    CHECK_THAT(forest.Predict(q).mean, WithinAbs(reference.Predict(q), 1e-12));
  }
}

TEST_CASE("RandomForest's bootstrap tree equals the reference tree on the resampled rows",
          "[domain][forest]") {
  // Bootstrap repeats are carried as weights; growing the reference tree on
  // the bootstrap sample written out row by row must give the same tree. The
  // sample is redrawn here as Fit draws it: one base seed from the caller's
  // engine, tree 0's engine seeded with DeriveSeed(base, 0), then N draws of
  // UniformIndex(N).
  RandomEngine data_rng(23);
  const int n = 80;
  const int d = 3;
  const Eigen::MatrixXd x = UniformMatrix(data_rng, n, d);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y(i) = std::cos(5.0 * x(i, 0)) - 2.0 * x(i, 1) + x(i, 2) * x(i, 2);

  RandomEngine fit_rng(99);
  RandomEngine replay(99);
  RandomEngine tree_rng(DeriveSeed(replay(), 0));
  std::vector<int> rows;
  for (int i = 0; i < n; ++i) rows.push_back(static_cast<int>(UniformIndex(tree_rng, n)));
  Eigen::MatrixXd resampled_x(n, d);
  Eigen::VectorXd resampled_y(n);
  for (int i = 0; i < n; ++i) {
    resampled_x.row(i) = x.row(rows[i]);
    resampled_y(i) = y(rows[i]);
  }
  const ReferenceTree reference(resampled_x, resampled_y);

  RandomForestOptions options = SingleExactTree();
  options.bootstrap = true;
  const RandomForest forest = RandomForest::Fit(x, y, options, fit_rng);
  const Eigen::MatrixXd queries = UniformMatrix(data_rng, 400, d);
  for (int i = 0; i < queries.rows(); ++i) {
    const Eigen::VectorXd q = queries.row(i).transpose();
    INFO("query " << i);
    CHECK_THAT(forest.Predict(q).mean, WithinAbs(reference.Predict(q), 1e-12));
  }
}

TEST_CASE("RandomForest reproduces a step function exactly", "[domain][forest]") {
  // 50 points on a 1-D step function with three levels.
  const int n = 50;
  Eigen::MatrixXd x(n, 1);
  Eigen::VectorXd y(n);
  const auto level = [](double u) { return u < 0.3 ? -3.0 : (u < 0.7 ? -1.0 : -2.0); };
  for (int i = 0; i < n; ++i) {
    x(i, 0) = (i + 0.5) / n;
    y(i) = level(x(i, 0));
  }

  SECTION("without bootstrap: zero training error, one split per step") {
    RandomEngine rng(1);
    RandomForestOptions options = SingleExactTree();
    options.num_trees = 3;
    const RandomForest forest = RandomForest::Fit(x, y, options, rng);
    for (int i = 0; i < n; ++i) {
      const ForestPrediction p = forest.Predict(x.row(i).transpose());
      CHECK(p.mean == y(i));
      CHECK(p.variance == 1e-10);
    }
    // Two thresholds, three pure leaves per tree.
    CHECK(forest.num_nodes() == 3 * 5);
  }

  SECTION("with bootstrap and log_y: exact, agreeing trees inside each level") {
    RandomEngine rng(2);
    const RandomForest forest = RandomForest::Fit(x, y, RandomForestOptions{}, rng);
    for (double u : {0.05, 0.15, 0.45, 0.5, 0.55, 0.85, 0.95}) {
      const ForestPrediction p = forest.Predict(Eigen::VectorXd::Constant(1, u));
      INFO("u = " << u);
      // A pure leaf of level c predicts ln(e^c + 1e-10).
      CHECK_THAT(p.mean, WithinAbs(std::log(std::exp(level(u)) + 1e-10), 1e-15));
      CHECK(p.variance == 1e-10);
    }
  }
}

TEST_CASE("RandomForest fits a 2-D four-cell board exactly", "[domain][forest]") {
  // Cell value 2·[x1 > 0.5] + [x0 > 0.5] on an 8 × 8 grid.
  Eigen::MatrixXd x(64, 2);
  Eigen::VectorXd y(64);
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      const int r = 8 * i + j;
      x(r, 0) = (i + 0.5) / 8;
      x(r, 1) = (j + 0.5) / 8;
      y(r) = 2.0 * (x(r, 1) > 0.5) + 1.0 * (x(r, 0) > 0.5);
    }
  }
  RandomEngine rng(4);
  RandomForestOptions options = SingleExactTree();
  options.num_trees = 5;
  const RandomForest forest = RandomForest::Fit(x, y, options, rng);
  for (int r = 0; r < 64; ++r) CHECK(forest.Predict(x.row(r).transpose()).mean == y(r));
  const Eigen::Vector2d centres[] = {{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}};
  for (int c = 0; c < 4; ++c) {
    const ForestPrediction p = forest.Predict(centres[c]);
    CHECK(p.mean == static_cast<double>(c));
    CHECK(p.variance == 1e-10);
  }
  // The greedy tree needs exactly 3 splits: 7 nodes per tree.
  CHECK(forest.num_nodes() == 5 * 7);
}

TEST_CASE("RandomForest averages a leaf's costs in the original scale with log_y",
          "[domain][forest]") {
  // Two samples share x = 0.2, so no threshold separates them and one leaf
  // holds y = −1 and y = −3. By hand: (e^−1 + e^−3)/2
  // = (0.36787944117144233 + 0.049787068367863944)/2 = 0.20883325476965314,
  // and ln(0.20883325476965314 + 1e-10) = −1.5662191690381218 (the 1e-10
  // moves it by 4.8e-10 from ln 0.20883325476965314 = −1.5662191695169727).
  Eigen::MatrixXd x(3, 1);
  x << 0.2, 0.2, 0.8;
  Eigen::VectorXd y(3);
  y << -1.0, -3.0, -0.5;
  RandomForestOptions options;
  options.num_trees = 1;
  options.bootstrap = false;
  RandomEngine rng(9);
  const RandomForest forest = RandomForest::Fit(x, y, options, rng);
  const double hand = std::log((std::exp(-1.0) + std::exp(-3.0)) / 2.0 + 1e-10);
  CHECK_THAT(hand, WithinAbs(-1.5662191690381218, 1e-15));
  CHECK_THAT(forest.Predict(Eigen::VectorXd::Constant(1, 0.2)).mean, WithinAbs(hand, 1e-15));
  CHECK_THAT(forest.Predict(Eigen::VectorXd::Constant(1, 0.4)).mean, WithinAbs(hand, 1e-15));
  CHECK_THAT(forest.Predict(Eigen::VectorXd::Constant(1, 0.9)).mean,
             WithinAbs(std::log(std::exp(-0.5) + 1e-10), 1e-15));

  // Without log_y the same leaf holds the plain mean.
  options.log_y = false;
  const RandomForest plain = RandomForest::Fit(x, y, options, rng);
  CHECK(plain.Predict(Eigen::VectorXd::Constant(1, 0.2)).mean == -2.0);

  // Very negative or very positive log costs do not overflow or underflow.
  y << -800.0, -801.0, 700.0;
  options.log_y = true;
  const RandomForest extreme = RandomForest::Fit(x, y, options, rng);
  CHECK_THAT(extreme.Predict(Eigen::VectorXd::Constant(1, 0.2)).mean,
             WithinAbs(std::log(1e-10), 1e-12));
  CHECK_THAT(extreme.Predict(Eigen::VectorXd::Constant(1, 0.9)).mean, WithinRel(700.0, 1e-15));
}

TEST_CASE("RandomForest's variance grows between differently valued regions",
          "[domain][forest]") {
  // A step at 0.5 seen through bootstraps: trees place the threshold at
  // different midpoints, so near the step they disagree, far from it they don't.
  const int n = 20;
  Eigen::MatrixXd x(n, 1);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = (i + 0.5) / n;
    y(i) = x(i, 0) < 0.5 ? -2.0 : 0.0;
  }
  RandomEngine rng(6);
  const RandomForest forest = RandomForest::Fit(x, y, RandomForestOptions{}, rng);
  double largest = 0.0;
  for (double u = 0.4; u <= 0.6; u += 0.005) {
    largest = std::max(largest, forest.Predict(Eigen::VectorXd::Constant(1, u)).variance);
  }
  CHECK(largest > 0.1);
  CHECK(forest.Predict(Eigen::VectorXd::Constant(1, 0.02)).variance == 1e-10);
  CHECK(forest.Predict(Eigen::VectorXd::Constant(1, 0.98)).variance == 1e-10);

  // The variance is the population variance of the per-tree values: with two
  // possible tree values a and b in proportion p, it is p (1 − p) (a − b)².
  const double a = std::log(std::exp(-2.0) + 1e-10);
  const double b = std::log(1.0 + 1e-10);
  for (double u = 0.4; u <= 0.6; u += 0.005) {
    const ForestPrediction pred = forest.Predict(Eigen::VectorXd::Constant(1, u));
    const double p = (pred.mean - b) / (a - b);
    CHECK_THAT(pred.variance, WithinAbs(std::max(p * (1 - p) * (a - b) * (a - b), 1e-10), 1e-12));
    // With 10 trees, p is a multiple of 1/10.
    CHECK_THAT(10.0 * p, WithinAbs(std::round(10.0 * p), 1e-9));
  }
}

TEST_CASE("RandomForest regresses a smooth function in 5-D", "[domain][forest]") {
  RandomEngine rng(13);
  const auto f = [](const Eigen::VectorXd& u) {
    return std::sin(3.0 * u(0)) + 2.0 * u(1) * u(1) - u(2);
  };
  const Eigen::MatrixXd x = UniformMatrix(rng, 400, 5);
  Eigen::VectorXd y(400);
  for (int i = 0; i < 400; ++i) y(i) = f(x.row(i).transpose());
  RandomForestOptions options;
  options.log_y = false;
  const RandomForest forest = RandomForest::Fit(x, y, options, rng);
  const Eigen::MatrixXd test = UniformMatrix(rng, 400, 5);
  double squared_error = 0.0;
  double spread = 0.0;
  Eigen::VectorXd truth(400);
  for (int i = 0; i < 400; ++i) truth(i) = f(test.row(i).transpose());
  const double centre = truth.mean();
  for (int i = 0; i < 400; ++i) {
    const double e = forest.Predict(test.row(i).transpose()).mean - truth(i);
    squared_error += e * e;
    spread += (truth(i) - centre) * (truth(i) - centre);
  }
  // R² > 0.85 on held-out points.
  CHECK(1.0 - squared_error / spread > 0.85);
}

TEST_CASE("RandomForest is a function of the engine state", "[domain][forest]") {
  RandomEngine data_rng(31);
  const Eigen::MatrixXd x = UniformMatrix(data_rng, 80, 6);
  const Eigen::VectorXd y = -UniformMatrix(data_rng, 80, 1).col(0) * 5.0;
  const Eigen::MatrixXd queries = UniformMatrix(data_rng, 200, 6);

  for (double ratio : {1.0, 0.5}) {
    RandomForestOptions options;
    options.max_features_ratio = ratio;
    RandomEngine a(100);
    RandomEngine b(100);
    RandomEngine c(101);
    const RandomForest fa = RandomForest::Fit(x, y, options, a);
    const RandomForest fb = RandomForest::Fit(x, y, options, b);
    const RandomForest fc = RandomForest::Fit(x, y, options, c);
    Eigen::VectorXd ma, va, mb, vb, mc, vc;
    fa.PredictMany(queries, &ma, &va);
    fb.PredictMany(queries, &mb, &vb);
    fc.PredictMany(queries, &mc, &vc);
    INFO("max_features_ratio = " << ratio);
    CHECK(ma == mb);
    CHECK(va == vb);
    CHECK((ma - mc).cwiseAbs().maxCoeff() > 1e-3);
    CHECK(a() == b());
  }
}

TEST_CASE("RandomForest::PredictMany equals Predict row by row", "[domain][forest]") {
  RandomEngine rng(77);
  const Eigen::MatrixXd x = UniformMatrix(rng, 120, 7);
  const Eigen::VectorXd y = UniformMatrix(rng, 120, 1).col(0);
  RandomForestOptions options;
  options.num_trees = 23;  // more trees than one lockstep batch
  const RandomForest forest = RandomForest::Fit(x, y, options, rng);
  CHECK(forest.num_trees() == 23);
  CHECK(forest.input_dim() == 7);
  const Eigen::MatrixXd queries = UniformMatrix(rng, 150, 7);  // not a multiple of the block
  Eigen::VectorXd mean, variance;
  forest.PredictMany(queries, &mean, &variance);
  REQUIRE(mean.size() == 150);
  REQUIRE(variance.size() == 150);
  for (int i = 0; i < 150; ++i) {
    const ForestPrediction p = forest.Predict(queries.row(i).transpose());
    CHECK(p.mean == mean(i));
    CHECK(p.variance == variance(i));
    CHECK(p.variance >= 1e-10);
  }
}

TEST_CASE("RandomForest::Predict does not allocate", "[domain][forest]") {
  RandomEngine rng(5);
  const Eigen::MatrixXd x = UniformMatrix(rng, 200, 50);
  const Eigen::VectorXd y = UniformMatrix(rng, 200, 1).col(0);
  const RandomForest forest = RandomForest::Fit(x, y, RandomForestOptions{}, rng);
  const Eigen::VectorXd q = UniformMatrix(rng, 50, 1).col(0);
  double sink = 0.0;
  std::int64_t allocations = -1;
  {
    testing::ScopedAllocationCount count;
    for (int i = 0; i < 100; ++i) sink += forest.Predict(q).mean;
    allocations = count.count();
  }
  CHECK(allocations == 0);
  CHECK(std::isfinite(sink));
}

TEST_CASE("RandomForest honours min_samples_leaf, min_samples_split and max_depth",
          "[domain][forest]") {
  const int n = 32;
  Eigen::MatrixXd x(n, 1);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    x(i, 0) = (i + 0.5) / n;
    y(i) = i;  // all distinct: an unconstrained tree isolates every sample
  }
  RandomEngine rng(3);
  RandomForestOptions options = SingleExactTree();
  CHECK(RandomForest::Fit(x, y, options, rng).num_nodes() == 2 * n - 1);

  options.max_depth = 1;
  const RandomForest stump = RandomForest::Fit(x, y, options, rng);
  CHECK(stump.num_nodes() == 3);
  CHECK(stump.Predict(Eigen::VectorXd::Constant(1, 0.0)).mean == 7.5);
  CHECK(stump.Predict(Eigen::VectorXd::Constant(1, 1.0)).mean == 23.5);

  options.max_depth = 1 << 20;
  options.min_samples_leaf = 4;
  // The ramp halves down to blocks of 4, which cannot split into two children of 4.
  CHECK(RandomForest::Fit(x, y, options, rng).num_nodes() == 2 * (n / 4) - 1);

  options.min_samples_leaf = 1;
  options.min_samples_split = 33;
  const RandomForest root_only = RandomForest::Fit(x, y, options, rng);
  CHECK(root_only.num_nodes() == 1);
  CHECK(root_only.Predict(Eigen::VectorXd::Constant(1, 0.3)).mean == 15.5);
}

TEST_CASE("RandomForest rejects bad input", "[domain][forest]") {
  RandomEngine rng(1);
  const Eigen::MatrixXd x = UniformMatrix(rng, 10, 3);
  const Eigen::VectorXd y = Eigen::VectorXd::Zero(10);
  const RandomForestOptions ok;

  CHECK_THROWS_AS(RandomForest::Fit(Eigen::MatrixXd(0, 3), Eigen::VectorXd(0), ok, rng),
                  InvalidArgument);
  CHECK_THROWS_AS(RandomForest::Fit(Eigen::MatrixXd(10, 0), y, ok, rng), InvalidArgument);
  CHECK_THROWS_AS(RandomForest::Fit(x, Eigen::VectorXd::Zero(9), ok, rng), InvalidArgument);
  Eigen::MatrixXd bad_x = x;
  bad_x(4, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(RandomForest::Fit(bad_x, y, ok, rng), InvalidArgument);
  Eigen::VectorXd bad_y = y;
  bad_y(2) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(RandomForest::Fit(x, bad_y, ok, rng), InvalidArgument);

  std::string error;
  RandomForestOptions options;
  CHECK(options.IsValid(&error));
  CHECK(error.empty());
  options.num_trees = 0;
  CHECK_FALSE(options.IsValid(&error));
  CHECK(error.find("num_trees") != std::string::npos);
  CHECK_THROWS_AS(RandomForest::Fit(x, y, options, rng), InvalidArgument);
  for (double ratio : {0.0, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    options = RandomForestOptions{};
    options.max_features_ratio = ratio;
    CHECK_FALSE(options.IsValid(nullptr));
  }
  options = RandomForestOptions{};
  options.min_samples_leaf = 0;
  CHECK_FALSE(options.IsValid(&error));
  CHECK(error.find("min_samples_leaf") != std::string::npos);
  options = RandomForestOptions{};
  options.max_depth = 0;
  CHECK_FALSE(options.IsValid(nullptr));
  options = RandomForestOptions{};
  options.min_samples_split = 0;
  CHECK_FALSE(options.IsValid(nullptr));

  const RandomForest forest = RandomForest::Fit(x, y, ok, rng);
  CHECK_THROWS_AS(forest.Predict(Eigen::VectorXd::Zero(2)), InvalidArgument);
  Eigen::VectorXd mean, variance;
  CHECK_THROWS_AS(forest.PredictMany(Eigen::MatrixXd::Zero(4, 2), &mean, &variance),
                  InvalidArgument);
  CHECK_THROWS_AS(forest.PredictMany(Eigen::MatrixXd::Zero(4, 3), nullptr, &variance),
                  InvalidArgument);

  const RandomForest empty;
  CHECK(empty.num_trees() == 0);
  CHECK(empty.input_dim() == 0);
  CHECK_THROWS_AS(empty.Predict(Eigen::VectorXd::Zero(3)), InvalidArgument);
}

}  // namespace
}  // namespace boptgmm
