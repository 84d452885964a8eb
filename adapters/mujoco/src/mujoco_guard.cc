#include "mujoco_guard.h"

#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace boptgmm::mujoco_internal {
namespace {

thread_local std::jmp_buf* t_error_jump = nullptr;
thread_local char t_error_message[512] = "";
thread_local char t_warning_message[512] = "";

void CopyMessage(char* destination, const char* message) {
  std::strncpy(destination, message != nullptr ? message : "(no message)", 511);
  destination[511] = '\0';
}

extern "C" void OnMujocoError(const char* message) {
  CopyMessage(t_error_message, message);
  if (t_error_jump != nullptr) std::longjmp(*t_error_jump, 1);
  // Only reachable from an unguarded call, which the adapter never makes.
  std::fprintf(stderr, "bopt-gmm: unguarded MuJoCo error: %s\n", t_error_message);
  std::abort();
}

extern "C" void OnMujocoWarning(const char* message) {
  // Warnings are also counted in mjData::warning, which the adapter checks
  // after every step; keeping the text avoids MuJoCo's log file and stdout.
  CopyMessage(t_warning_message, message);
}

}  // namespace

void InstallHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = OnMujocoError;
    mju_user_warning = OnMujocoWarning;
  });
}

const char* LastErrorMessage() { return t_error_message; }
const char* LastWarningMessage() { return t_warning_message; }

namespace {

// Runs `call` with this thread's MuJoCo error handler jumping back here.
// setjmp sits in this frame, which stays alive for the whole call. Only
// trivially destructible state may live between setjmp and a longjmp, and the
// previous jump target is restored on both paths (guards may nest). Returns
// false when MuJoCo reported an error.
template <typename Call>
bool RunGuarded(Call&& call) noexcept {
  std::jmp_buf here;
  std::jmp_buf* const previous = t_error_jump;
  if (setjmp(here) != 0) {
    t_error_jump = previous;
    return false;
  }
  t_error_jump = &here;
  call();
  t_error_jump = previous;
  return true;
}

}  // namespace

bool GuardedStep(const mjModel* model, mjData* data) noexcept {
  return RunGuarded([&] { mj_step(model, data); });
}

bool GuardedForward(const mjModel* model, mjData* data) noexcept {
  return RunGuarded([&] { mj_forward(model, data); });
}

bool GuardedReset(const mjModel* model, mjData* data) noexcept {
  return RunGuarded([&] { mj_resetData(model, data); });
}

mjData* GuardedMakeData(const mjModel* model) noexcept {
  mjData* data = nullptr;
  if (!RunGuarded([&] { data = mj_makeData(model); })) return nullptr;
  return data;
}

bool GuardedCall(void (*call)(void* context), void* context) noexcept {
  return RunGuarded([&] { call(context); });
}

}  // namespace boptgmm::mujoco_internal
