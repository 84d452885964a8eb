#pragma once
/// @file
/// Scrambled Sobol points for the optimiser's initial design.

#include <Eigen/Core>

#include "boptgmm/domain/random.h"

namespace boptgmm {

/// `count` points of a D-dimensional Sobol sequence in [0, 1)^D, scrambled by
/// a random linear matrix scramble plus a digital shift drawn from `rng`
/// (Matoušek's LMS + digital shift, SciPy's default), one point per row.
/// The integer points come from Boost.Random's sobol engine (Joe–Kuo
/// direction numbers), preceded by the sequence's first point, the origin,
/// which Boost skips; so every block of 2^m consecutive points starting at a
/// multiple of 2^m stratifies each coordinate into 2^m equal bins. The
/// scramble acts on the top 53 binary digits of each coordinate (a random
/// lower-triangular GF(2) matrix with unit diagonal per dimension, then an
/// XOR shift); being linear, applying it to the points equals applying it to
/// the direction numbers. Values are multiples of 2^-53, exact in a double.
/// The engine advances by exactly 54·D draws, whatever `count` is, so a
/// shorter design is a prefix of a longer one from the same engine state.
/// @param dims   1 ≤ D ≤ 3667 (Boost's table).
/// @param count  ≥ 0.
/// @throws InvalidArgument on out-of-range arguments.
Eigen::MatrixXd ScrambledSobol(int dims, int count, RandomEngine& rng);

}  // namespace boptgmm
