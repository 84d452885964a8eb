#pragma once
// The built-in methods, one file each; MethodOf (run_methods.cc) maps the
// settings' method to them.

#include "boptgmm/application/run_method.h"

namespace boptgmm {

const RunMethod& BayesianOptimizationMethod();  // method_bopt.cc
const RunMethod& OnlineGmmMethod();             // method_online_gmm.cc

}  // namespace boptgmm
