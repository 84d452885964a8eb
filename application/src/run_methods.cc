#include "run_methods.h"

#include "boptgmm/domain/errors.h"

namespace boptgmm {

const RunMethod& MethodOf(OptimizationMethod method) {
  switch (method) {
    case OptimizationMethod::kBayesian:
      return BayesianOptimizationMethod();
    case OptimizationMethod::kOnlineGmm:
      return OnlineGmmMethod();
  }
  throw InvalidArgument("MethodOf: unknown method " + std::to_string(static_cast<int>(method)));
}

}  // namespace boptgmm
