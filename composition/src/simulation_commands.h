#pragma once
// The simulation sub-commands of bopt-gmm (MuJoCo tasks). Same contract as
// commands.h: argv[0] is the command name, the result is the exit code.

namespace boptgmm::cli {

/// `demos --task T --count N --seed S --out FILE`: scripted demonstrations.
int RunDemos(int argc, char** argv);
/// `evaluate --task T --policy FILE --episodes N --seed S [--threads M]`.
int RunEvaluate(int argc, char** argv);

}  // namespace boptgmm::cli
