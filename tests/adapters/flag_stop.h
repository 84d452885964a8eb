#pragma once
// A StopRequest that a test raises by hand, for servers run on a thread
// (ServeEnvironmentOverDds) that poll it.

#include <atomic>

#include "boptgmm/application/ports/run_events.h"

namespace boptgmm::testing {

class FlagStop final : public StopRequest {
 public:
  void Request() { flag_ = true; }

 private:
  bool DoRequested() const noexcept override { return flag_.load(); }
  std::atomic<bool> flag_{false};
};

}  // namespace boptgmm::testing
