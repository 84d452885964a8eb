#include "test_functions.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <utility>

#include "boptgmm/domain/errors.h"

namespace boptgmm::bench {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Branin(const Eigen::VectorXd& x) {
  const double b = 5.1 / (4.0 * kPi * kPi);
  const double c = 5.0 / kPi;
  const double t = 1.0 / (8.0 * kPi);
  const double q = x[1] - b * x[0] * x[0] + c * x[0] - 6.0;
  return q * q + 10.0 * (1.0 - t) * std::cos(x[0]) + 10.0;
}

// f(x) = −Σ_i α_i exp(−Σ_j A_ij (x_j − P_ij)²) (Dixon & Szegő coefficients).
template <int D>
double Hartmann(const Eigen::VectorXd& x, const double (&a)[4][D], const double (&p)[4][D]) {
  constexpr double alpha[4] = {1.0, 1.2, 3.0, 3.2};
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    double inner = 0.0;
    for (int j = 0; j < D; ++j) inner += a[i][j] * (x[j] - p[i][j]) * (x[j] - p[i][j]);
    sum += alpha[i] * std::exp(-inner);
  }
  return -sum;
}

double Hartmann3(const Eigen::VectorXd& x) {
  static constexpr double a[4][3] = {{3.0, 10.0, 30.0}, {0.1, 10.0, 35.0},
                                     {3.0, 10.0, 30.0}, {0.1, 10.0, 35.0}};
  static constexpr double p[4][3] = {{0.3689, 0.1170, 0.2673}, {0.4699, 0.4387, 0.7470},
                                     {0.1091, 0.8732, 0.5547}, {0.0381, 0.5743, 0.8828}};
  return Hartmann<3>(x, a, p);
}

double Hartmann6(const Eigen::VectorXd& x) {
  static constexpr double a[4][6] = {{10.0, 3.0, 17.0, 3.5, 1.7, 8.0},
                                     {0.05, 10.0, 17.0, 0.1, 8.0, 14.0},
                                     {3.0, 3.5, 1.7, 10.0, 17.0, 8.0},
                                     {17.0, 8.0, 0.05, 10.0, 0.1, 14.0}};
  static constexpr double p[4][6] = {{0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886},
                                     {0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991},
                                     {0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650},
                                     {0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381}};
  return Hartmann<6>(x, a, p);
}

double Ackley(const Eigen::VectorXd& x) {
  const double n = static_cast<double>(x.size());
  const double squares = x.squaredNorm() / n;
  double cosines = 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) cosines += std::cos(2.0 * kPi * x[i]);
  return -20.0 * std::exp(-0.2 * std::sqrt(squares)) - std::exp(cosines / n) + 20.0 + std::exp(1.0);
}

double Levy(const Eigen::VectorXd& x) {
  const Eigen::Index d = x.size();
  auto w = [&](Eigen::Index i) { return 1.0 + (x[i] - 1.0) / 4.0; };
  const double s0 = std::sin(kPi * w(0));
  double sum = s0 * s0;
  for (Eigen::Index i = 0; i + 1 < d; ++i) {
    const double wi = w(i);
    const double s = std::sin(kPi * wi + 1.0);
    sum += (wi - 1.0) * (wi - 1.0) * (1.0 + 10.0 * s * s);
  }
  const double wd = w(d - 1);
  const double sd = std::sin(2.0 * kPi * wd);
  return sum + (wd - 1.0) * (wd - 1.0) * (1.0 + sd * sd);
}

double Rosenbrock(const Eigen::VectorXd& x) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
    const double a = x[i + 1] - x[i] * x[i];
    const double b = x[i] - 1.0;
    sum += 100.0 * a * a + b * b;
  }
  return sum;
}

TestFunction Box(std::string name, int dims, double lo, double hi, double minimum,
                 std::function<double(const Eigen::VectorXd&)> f) {
  return TestFunction{std::move(name), dims, Eigen::VectorXd::Constant(dims, lo),
                      Eigen::VectorXd::Constant(dims, hi), minimum, std::move(f)};
}

void RequireDims(const std::string& name, int dims, int required) {
  if (dims != required) {
    std::ostringstream message;
    message << "test function '" << name << "' has " << required << " dimensions, not " << dims;
    throw InvalidArgument(message.str());
  }
}

}  // namespace

std::vector<std::string> TestFunctionNames() {
  return {"branin", "hartmann3", "hartmann6", "ackley", "levy", "rosenbrock"};
}

TestFunction MakeTestFunction(const std::string& name, int dims) {
  if (name == "branin") {
    RequireDims(name, dims, 2);
    TestFunction f = Box(name, 2, -5.0, 10.0, 0.397887, Branin);
    f.lower[1] = 0.0;
    f.upper[1] = 15.0;
    return f;
  }
  if (name == "hartmann3") {
    RequireDims(name, dims, 3);
    return Box(name, 3, 0.0, 1.0, -3.86278, Hartmann3);
  }
  if (name == "hartmann6") {
    RequireDims(name, dims, 6);
    return Box(name, 6, 0.0, 1.0, -3.32237, Hartmann6);
  }
  const bool any_dims = name == "ackley" || name == "levy" || name == "rosenbrock";
  if (any_dims && dims < 2) {
    std::ostringstream message;
    message << "test function '" << name << "' needs at least 2 dimensions, not " << dims;
    throw InvalidArgument(message.str());
  }
  if (name == "ackley") return Box(name, dims, -5.0, 10.0, 0.0, Ackley);
  if (name == "levy") return Box(name, dims, -10.0, 10.0, 0.0, Levy);
  if (name == "rosenbrock") return Box(name, dims, -5.0, 10.0, 0.0, Rosenbrock);
  throw InvalidArgument("unknown test function '" + name +
                        "' (branin, hartmann3, hartmann6, ackley, levy, rosenbrock, noisy-binary)");
}

NoisyBinaryTask::NoisyBinaryTask(int dims, double width, double p0, int active, int episodes,
                                 std::uint64_t seed)
    : dims_(dims), episodes_(episodes) {
  std::ostringstream message;
  if (dims < 1) message << "dims " << dims << " < 1; ";
  if (active < 1 || active > dims) message << "active " << active << " not in [1, " << dims << "]; ";
  if (!(width > 0.0 && std::isfinite(width))) message << "width " << width << " <= 0; ";
  if (!(p0 > 0.0 && p0 < 1.0)) message << "p0 " << p0 << " not in (0, 1); ";
  if (episodes < 1) message << "episodes " << episodes << " < 1; ";
  if (!message.str().empty()) throw InvalidArgument("NoisyBinaryTask: " + message.str());

  RandomEngine rng(seed);
  // The active coordinates: the first A of a seeded permutation, in order.
  std::vector<int> order(dims);
  std::iota(order.begin(), order.end(), 0);
  for (int i = dims - 1; i > 0; --i) {
    const int j = static_cast<int>(UniformIndex(rng, static_cast<std::uint64_t>(i) + 1));
    std::swap(order[i], order[j]);
  }
  active_.assign(order.begin(), order.begin() + active);
  std::sort(active_.begin(), active_.end());

  scale_ = 2.0 * width * width * active / 6.0;
  // p(c) = exp(−r² / scale) = p0.
  const double r = std::sqrt(scale_ * std::log(1.0 / p0));
  Eigen::VectorXd u(active);
  for (int i = 0; i < active; ++i) u[i] = 2.0 * UniformUnit(rng) - 1.0;
  u /= u.norm();
  optimum_ = Eigen::VectorXd::Constant(dims, 0.5);
  for (int i = 0; i < active; ++i) optimum_[active_[i]] = 0.5 + r * u[i];
}

double NoisyBinaryTask::SuccessProbability(const Eigen::VectorXd& unit) const {
  double squared = 0.0;
  for (const int i : active_) squared += (unit[i] - optimum_[i]) * (unit[i] - optimum_[i]);
  return std::exp(-squared / scale_);
}

double NoisyBinaryTask::Evaluate(const Eigen::VectorXd& unit, RandomEngine& rng) const {
  const double p = SuccessProbability(unit);
  int successes = 0;
  for (int e = 0; e < episodes_; ++e) successes += UniformUnit(rng) < p ? 1 : 0;
  return static_cast<double>(successes) / episodes_;
}

}  // namespace boptgmm::bench
