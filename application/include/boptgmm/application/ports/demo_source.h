#pragma once
/// @file
/// The port through which use-cases obtain demonstrations.

#include <string>
#include <vector>

#include "boptgmm/domain/demonstration.h"

namespace boptgmm {

/// A source of demonstrated trajectories (a CSV file, a generator, a robot
/// recording). Not copyable or movable; owned through a std::unique_ptr made by
/// an adapter's factory.
class DemoSource {
 public:
  virtual ~DemoSource() = default;
  DemoSource(const DemoSource&) = delete;
  DemoSource& operator=(const DemoSource&) = delete;
  DemoSource(DemoSource&&) = delete;
  DemoSource& operator=(DemoSource&&) = delete;

  /// Every demonstration, in the source's order, positions in the object frame
  /// (metres), times in seconds.
  /// @throws ExternalError (a subclass) when the source cannot be read or is
  ///         malformed, including when it holds no demonstration at all.
  std::vector<Demonstration> Load();

  /// Where the demonstrations come from, e.g. a file path; recorded in a
  /// policy's provenance and used in messages.
  std::string Describe() const { return DoDescribe(); }

 protected:
  DemoSource() = default;

 private:
  virtual std::vector<Demonstration> DoLoad() = 0;
  virtual std::string DoDescribe() const = 0;
};

}  // namespace boptgmm
