#pragma once
/// @file
/// The error types every layer of bopt-gmm throws and catches.
///
/// The project reports errors in three tiers, with typed exceptions for the
/// first two: misuse of an API throws InvalidArgument naming the offending values; failures from outside
/// (a malformed file, a dead robot, a busy database) throw a subclass of
/// ExternalError that use-cases catch at their boundary; numerical outcomes
/// that are not errors come back in summary structs.

#include <stdexcept>
#include <string>

namespace boptgmm {

/// Base of every exception bopt-gmm throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A caller broke a documented precondition (wrong dimension, NaN input,
/// inverted bounds, ...). The message names the values involved.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// A numerical procedure could not produce a result from valid input, e.g. EM
/// on degenerate data. The message says what to change.
class NumericalError : public Error {
 public:
  using Error::Error;
};

/// Something outside the process failed: a file, a device, a database. Ports
/// throw subclasses of this; use-cases catch it at their boundary.
class ExternalError : public Error {
 public:
  using Error::Error;
};

}  // namespace boptgmm
