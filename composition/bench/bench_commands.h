#pragma once
/// @file
/// The sub-commands of bopt-gmm-bench. Each parses its own arguments
/// (argv[0] is the sub-command name) and returns a process exit code.

namespace boptgmm::bench {

/// `gmr [--queries N] [--repeats R] [--components K...]`: GMR evaluation time
/// per query on the |S| = 3 fast path and the general path, and the heap
/// allocations counted in the timed loops (exit 1 if any).
int RunGmr(int argc, char** argv);
/// `em [--repeats N] [--components K] [--n-init N] [--standardise-init]
/// [--exhaustive | --race [--race-iterations N] [--race-survivors N]] [--seeds N]
/// [--write-data FILE]`: EM fit time and mean log-likelihood on a fixed-seed
/// set of 10 demos x 200 samples; --write-data saves the rows for
/// scripts/compare_sklearn.py.
int RunEm(int argc, char** argv);
/// `optimizer --function NAME --dims D --budget N --seeds S [--strategy ...]`:
/// optimisation traces as CSV on test functions and the noisy binary task.
int RunOptimizer(int argc, char** argv);

/// `surrogate [--repeats N] [--points M]`: random-forest fit and prediction
/// time, acquisition and Sobol cost.
int RunSurrogate(int argc, char** argv);

/// `simulation [--episodes N] [--threads M]`: MuJoCo physics, control and
/// episode throughput per task on 1 and 2 threads.
int RunSimulation(int argc, char** argv);

/// `calibrate --task T [...]`: demos, base GMM success rate and a short
/// optimiser search per update space, re-evaluated on held-out episodes.
int RunCalibrate(int argc, char** argv);

/// `trial-store [--episodes N] [--rows R] [--dir DIR]`: time of one
/// AddEpisode in the SQLite store with synchronous=FULL and NORMAL.
int RunTrialStore(int argc, char** argv);

/// `dds [--episodes N] [--real-time-episodes M] [--time-scale X] [--domain D]`:
/// the DDS control loop against bopt-gmm-simbot on loopback: latency from a
/// state's arrival to the command's write, real-time period jitter, heap
/// allocations per step.
int RunDds(int argc, char** argv);

/// `tags [--repeats N] [--threads T] [--tag-size M] [--no-accuracy]`: the
/// AprilTag sensor's per-frame core on synthetic frames: detection + pose
/// time per 640×480 and 1280×720 frame, frames/s on 1 and T threads, and
/// the error distributions per distance band and pose method.
int RunTags(int argc, char** argv);
/// `render [--frames N] [--task T]`: the MuJoCo scene camera's setup time and
/// time per frame at 640x480 and 1280x720, with and without pixel noise, and
/// frames/s of two cameras on two threads.
int RunRender(int argc, char** argv);

}  // namespace boptgmm::bench
