#pragma once
/// @file
/// The port for what only a person can do on a real cell: reset the scene
/// before an episode, and decide what happens after an episode was aborted
/// (the robot faulted or vanished): fix it and go on, or stop the run, which
/// stays resumable.
///
/// Adapters: a terminal operator (infrastructure: a prompt on the terminal,
/// Enter or q), an unattended one for cells that recover by themselves, and
/// scripted fakes in the tests.

#include <string>

namespace boptgmm {

/// What the operator decided.
enum class OperatorDecision {
  /// Go on: the scene is reset / the robot is fixed; the episode runs (again).
  kContinue,
  /// Stop the run now; it is stored as interrupted and can be resumed.
  kStopRun,
};

/// What the operator is asked about.
struct OperatorPrompt {
  /// The cell ("robot ns1"), empty for a single unnamed one.
  std::string cell;
  /// The task name ("drawer").
  std::string task;
  /// Which episode, for the person ("training trial 3, episode 2").
  std::string episode;
  /// What happened (the abort reason), empty for a scene reset.
  std::string message;
};

/// A person at the cell. Calls may block for as long as the person takes;
/// the episode runner makes them one at a time (never concurrently), from
/// any of its threads.
class CellOperator {
 public:
  virtual ~CellOperator() = default;
  CellOperator(const CellOperator&) = delete;
  CellOperator& operator=(const CellOperator&) = delete;
  CellOperator(CellOperator&&) = delete;
  CellOperator& operator=(CellOperator&&) = delete;

  /// Before an episode on a cell whose scene a person resets
  /// (EnvironmentInfo::scene_reset_by_operator): "reset the scene and press
  /// Enter". Never throws for the person's answer; @throws ExternalError
  /// when nobody can be asked (the terminal closed).
  OperatorDecision ResetScene(const OperatorPrompt& prompt) { return DoResetScene(prompt); }

  /// After an episode was aborted (EpisodeStatus::kAborted): "fix it and
  /// press Enter, or q to stop the run". kContinue runs the episode again
  /// with the same seed. @throws ExternalError as ResetScene.
  OperatorDecision EpisodeAborted(const OperatorPrompt& prompt) {
    return DoEpisodeAborted(prompt);
  }

 protected:
  CellOperator() = default;

 private:
  virtual OperatorDecision DoResetScene(const OperatorPrompt& prompt) = 0;
  virtual OperatorDecision DoEpisodeAborted(const OperatorPrompt& prompt) = 0;
};

}  // namespace boptgmm
