#pragma once
// Private: turns MuJoCo's fatal errors into return values.
//
// MuJoCo reports fatal errors through the global function pointer
// mju_user_error and must not return from it (the default handler prints and
// exits). Throwing a C++ exception through MuJoCo's C frames is undefined
// behaviour, so the handler copies the message into thread-local storage and
// longjmps back to the guard that made the call, as MuJoCo's own Python
// bindings do. Guards only wrap calls into MuJoCo's C engine (mj_step,
// mj_forward, mj_resetData, mj_makeData), whose frames hold no C++ objects.

#include <mujoco/mujoco.h>

namespace boptgmm::mujoco_internal {

/// Installs the error and warning handlers once per process (thread-safe).
void InstallHandlers();

/// The message of the last MuJoCo error or warning on this thread.
const char* LastErrorMessage();
const char* LastWarningMessage();

/// mj_step; false when MuJoCo raised an error (see LastErrorMessage()).
bool GuardedStep(const mjModel* model, mjData* data) noexcept;
/// mj_forward; false on a MuJoCo error.
bool GuardedForward(const mjModel* model, mjData* data) noexcept;
/// mj_resetData; false on a MuJoCo error.
bool GuardedReset(const mjModel* model, mjData* data) noexcept;
/// mj_makeData; nullptr on a MuJoCo error.
mjData* GuardedMakeData(const mjModel* model) noexcept;
/// call(context) for any other MuJoCo call (the renderer's); false on a
/// MuJoCo error. `call` must hold no C++ objects with destructors.
bool GuardedCall(void (*call)(void* context), void* context) noexcept;

}  // namespace boptgmm::mujoco_internal
