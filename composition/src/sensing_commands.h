#pragma once
// The camera tools of bopt-gmm (AprilTag success sensing). Same contract as
// commands.h: argv[0] is the command name, the result is the exit code.

namespace boptgmm::cli {

/// `sense --sensor-config FILE [--frames N] [--annotate DIR]`: what the
/// sensor sees, frame by frame.
int RunSense(int argc, char** argv);
/// `calibrate-camera --images DIR --output FILE [--board 9x6] [--square M]`.
int RunCalibrateCamera(int argc, char** argv);

}  // namespace boptgmm::cli
