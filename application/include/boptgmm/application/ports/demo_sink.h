#pragma once
/// @file
/// The port through which demonstrations are recorded (e.g. written to a file).

#include <string>
#include <vector>

#include "boptgmm/domain/demonstration.h"

namespace boptgmm {

/// Somewhere demonstrations can be stored for later fitting. Not copyable or
/// movable.
class DemoSink {
 public:
  virtual ~DemoSink() = default;
  DemoSink(const DemoSink&) = delete;
  DemoSink& operator=(const DemoSink&) = delete;
  DemoSink(DemoSink&&) = delete;
  DemoSink& operator=(DemoSink&&) = delete;

  /// Stores `demonstrations`, replacing whatever the sink held before.
  /// @throws InvalidArgument when the list is empty or the demonstrations
  ///         disagree in shape (some with velocities, some without).
  /// @throws ExternalError (a subclass) when storing fails.
  void Save(const std::vector<Demonstration>& demonstrations);

  /// Where the demonstrations go, for messages.
  std::string Describe() const { return DoDescribe(); }

 protected:
  DemoSink() = default;

 private:
  virtual void DoSave(const std::vector<Demonstration>& demonstrations) = 0;
  virtual std::string DoDescribe() const = 0;
};

}  // namespace boptgmm
