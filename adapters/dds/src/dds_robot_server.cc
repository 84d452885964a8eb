#include "boptgmm/adapters/dds/dds_robot_server.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <string>

#include "dds_entities.h"

namespace boptgmm {
namespace {

constexpr std::size_t kMaxFaults = 8;
constexpr std::uint32_t kMaxFaultMilliseconds = 3'600'000;
// Commands held back by a delay fault; when full the oldest is dropped.
constexpr std::size_t kDelayedCommands = 64;
constexpr std::int64_t kMillisecond = 1'000'000;
// Status at 2 Hz (wall time); stop polled at least this often.
constexpr std::int64_t kStatusPeriodNs = 500 * kMillisecond;
constexpr std::int64_t kMaxWaitNs = 50 * kMillisecond;
// A state sample that nothing answered is sent again after this (wall
// time): state is best-effort, and a late-matched reader needs one.
constexpr std::int64_t kRepublishNs = 100 * kMillisecond;

// EpisodeState_.status and RobotStatus_.state / mode codes (docs/robots.md).
constexpr std::uint8_t kStatusAborted = 5;
constexpr std::uint8_t kStateReady = 0;
constexpr std::uint8_t kStateResetting = 1;
constexpr std::uint8_t kStateInEpisode = 2;
constexpr std::uint8_t kStateFault = 3;

char kObjectFrame[] = "object";
char kWorldFrame[] = "world";
char kNoText[] = "";

std::uint8_t StatusCode(EpisodeStatus status) {
  switch (status) {
    case EpisodeStatus::kRunning: return 0;
    case EpisodeStatus::kSuccess: return 1;
    case EpisodeStatus::kHorizon: return 2;
    case EpisodeStatus::kLeftWorkspace: return 3;
    case EpisodeStatus::kSimulationError: return 4;
    case EpisodeStatus::kAborted: return kStatusAborted;
  }
  return kStatusAborted;
}

std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

geometry_msgs_msg_dds__Point_ ToPoint(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
geometry_msgs_msg_dds__Vector3_ ToVector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// A fault waiting for its step count, or none.
struct PendingFault {
  bool used = false;
  RobotFaultKind kind = RobotFaultKind::kClear;
  std::uint32_t duration_ms = 0;
  std::uint64_t at_step = 0;  // acts once steps_ >= at_step
  std::string message;
};

// A command as it arrived (wall time), waiting for a delay fault.
struct HeldCommand {
  std::int64_t due_ns = 0;  // steady time it takes effect
  std::int64_t stamp_ns = 0;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
};

class RobotServer {
 public:
  RobotServer(const DdsRobotServerConfig& config, Environment& environment)
      : config_(config),
        environment_(environment),
        info_(environment.info()),
        period_ns_(std::llround(info_.control_period.count() * 1e9)),
        participant_(config.domain_id, config.dds_config),
        topics_(participant_, config.robot_namespace),
        cmd_reader_(participant_, topics_.cmd_twist),
        request_reader_(participant_, topics_.reset_request),
        heartbeat_reader_(participant_, topics_.heartbeat),
        fault_reader_(participant_, topics_.fault_injection),
        pose_writer_(participant_, topics_.ee_pose),
        wrench_writer_(participant_, topics_.wrench),
        state_writer_(participant_, topics_.episode_state),
        reply_writer_(participant_, topics_.reset_reply),
        status_writer_(participant_, topics_.robot_status),
        waitset_(participant_),
        command_(geometry_msgs_msg_dds__TwistStamped__desc),
        request_(boptgmm_msgs_msg_dds__ResetRequest__desc),
        heartbeat_(boptgmm_msgs_msg_dds__Heartbeat__desc),
        fault_(boptgmm_msgs_msg_dds__FaultInjection__desc) {
    waitset_.AttachData(cmd_reader_);
    waitset_.AttachData(request_reader_);
    waitset_.AttachData(fault_reader_);
    waitset_.AttachStatus(heartbeat_reader_.get(), DDS_LIVELINESS_CHANGED_STATUS,
                          heartbeat_reader_.topic_name());
    message_.reserve(256);
    fault_text_.reserve(256);
    for (PendingFault& f : pending_) f.message.reserve(256);
    steady_origin_ns_ = SteadyNs();
    clock_ns_ = WallNs();
    wall_origin_ns_ = clock_ns_;
    for (const RobotFaultInjection& f : config.faults) {
      AddFault(f.kind, f.duration_ms, f.after_steps, f.message);
    }
  }

  DdsRobotServerSummary Run(const StopRequest& stop, const std::function<void()>& on_ready) {
    PublishStatus();
    if (on_ready) on_ready();
    while (!stop.requested()) {
      const std::int64_t now = SteadyNs();
      AdvanceClock(now);
      TakeFaults();
      TakeResetRequests();
      TakeCommands(now);
      ExpireFaults(now);
      WatchHeartbeat();
      if (config_.mode == DdsRobotMode::kLockStep) {
        StepLockStep(now);
      } else if (now >= next_tick_ns_) {
        TickRealTime(now);
      }
      if (!frozen_ && !dropping_ && has_sample_ && now - last_publish_ns_ >= kRepublishNs) {
        PublishSample(now);
      }
      if (status_changed_ || now - last_status_ns_ >= kStatusPeriodNs) PublishStatus();
      waitset_.Wait(WaitTime(SteadyNs()));
      ++summary_.wakeups;
    }
    if (episode_running_) {
      EndAborted("robot server stopped");
      PublishSample(SteadyNs());
    }
    episode_running_ = false;
    UpdateState();
    PublishStatus();
    return summary_;
  }

 private:
  // The robot clock: wall time at start, then (real time) scaled steady
  // time; in lock-step it moves only with steps and resets.
  void AdvanceClock(std::int64_t steady_now) {
    if (config_.mode != DdsRobotMode::kRealTime) return;
    clock_ns_ = std::max(clock_ns_, RobotTimeAt(steady_now));
  }

  // The real-time robot clock at steady time `steady_ns`.
  std::int64_t RobotTimeAt(std::int64_t steady_ns) const {
    const auto elapsed = static_cast<double>(steady_ns - steady_origin_ns_);
    return wall_origin_ns_ + std::llround(elapsed * config_.time_scale);
  }

  std::int64_t RealPeriodNs() const {
    return std::max<std::int64_t>(1, std::llround(static_cast<double>(period_ns_) / config_.time_scale));
  }

  std::int64_t WaitTime(std::int64_t now) const {
    std::int64_t until = now + kMaxWaitNs;
    if (config_.mode == DdsRobotMode::kRealTime && episode_running_) {
      until = std::min(until, next_tick_ns_);
    }
    // Real time takes held commands at its ticks; lock-step when they are due.
    if (config_.mode == DdsRobotMode::kLockStep && held_count_ > 0) {
      until = std::min(until, held_[held_first_].due_ns);
    }
    if (drop_until_ns_ > 0) until = std::min(until, drop_until_ns_);
    if (freeze_until_ns_ > 0) until = std::min(until, freeze_until_ns_);
    return std::max<std::int64_t>(0, until - now);
  }

  // --- faults ---------------------------------------------------------

  void AddFault(RobotFaultKind kind, std::uint32_t duration_ms, std::uint32_t after_steps,
                const char* message) {
    for (PendingFault& f : pending_) {
      if (f.used) continue;
      f.used = true;
      f.kind = kind;
      f.duration_ms = std::min(duration_ms, kMaxFaultMilliseconds);
      f.at_step = summary_.steps + after_steps;
      f.message.assign(message != nullptr ? message : "");
      return;
    }
  }

  void AddFault(RobotFaultKind kind, std::uint32_t duration_ms, std::uint32_t after_steps,
                const std::string& message) {
    AddFault(kind, duration_ms, after_steps, message.c_str());
  }

  void TakeFaults() {
    while (fault_reader_.Take(&fault_.value()) == 1) {
      const auto& f = fault_.value();
      if (f.kind < 1 || f.kind > 6) continue;  // not a kind of this protocol version
      AddFault(static_cast<RobotFaultKind>(f.kind), f.duration_ms, f.after_steps, f.message);
    }
    ApplyDueFaults();
  }

  void ApplyDueFaults() {
    for (PendingFault& f : pending_) {
      if (!f.used || summary_.steps < f.at_step) continue;
      f.used = false;
      Apply(f);
    }
  }

  void Apply(const PendingFault& f) {
    const std::int64_t now = SteadyNs();
    const std::int64_t duration_ns = static_cast<std::int64_t>(f.duration_ms) * kMillisecond;
    switch (f.kind) {
      case RobotFaultKind::kDropState:
        dropping_ = true;
        drop_until_ns_ = now + duration_ns;
        break;
      case RobotFaultKind::kFreeze:
        frozen_ = true;
        freeze_until_ns_ = f.duration_ms > 0 ? now + duration_ns : 0;
        break;
      case RobotFaultKind::kExit:
        ::_exit(3);  // a crash: no destructors, no goodbye to the peers
      case RobotFaultKind::kDelayCommands:
        delay_ns_ = duration_ns;
        break;
      case RobotFaultKind::kFaultStatus:
        faulted_ = true;
        fault_text_.assign(f.message.empty() ? std::string("injected fault") : f.message);
        if (episode_running_) {
          EndAborted(("robot fault: " + fault_text_).c_str());
          PublishSample(now);
        }
        UpdateState();
        break;
      case RobotFaultKind::kClear:
        dropping_ = frozen_ = faulted_ = false;
        drop_until_ns_ = freeze_until_ns_ = 0;
        delay_ns_ = 0;
        fault_text_.clear();
        UpdateState();
        break;
    }
  }

  void ExpireFaults(std::int64_t now) {
    if (dropping_ && now >= drop_until_ns_) {
      dropping_ = false;
      drop_until_ns_ = 0;
      if (has_sample_) PublishSample(now);
    }
    if (frozen_ && freeze_until_ns_ > 0 && now >= freeze_until_ns_) {
      frozen_ = false;
      freeze_until_ns_ = 0;
      next_tick_ns_ = now;
      if (has_sample_) PublishSample(now);
    }
  }

  // --- the controller's heartbeat -----------------------------------------

  void WatchHeartbeat() {
    while (heartbeat_reader_.Take(&heartbeat_.value()) == 1) {
    }
    const int alive = dds::AliveWriters(heartbeat_reader_);
    if (alive < 0 || !episode_running_) return;
    if (alive > 0) {
      controller_seen_ = true;
    } else if (controller_seen_) {
      EndAborted("controller lost: its heartbeat's liveliness expired");
      PublishSample(SteadyNs());
    }
  }

  // --- resets ---------------------------------------------------------------

  void TakeResetRequests() {
    while (request_reader_.Take(&request_.value()) == 1) {
      const auto& r = request_.value();
      if (frozen_) continue;  // a frozen robot answers nothing
      if (has_reply_ && r.request_id == reply_.request_id) {
        reply_writer_.Write(&reply_);  // a repeated request: the same answer, no second reset
        continue;
      }
      Reset(r.request_id, r.episode_seed, r.task != nullptr ? r.task : "");
    }
  }

  void Reset(std::uint64_t request_id, std::uint64_t seed, const std::string& task) {
    reply_ = {};
    reply_.request_id = request_id;
    reply_.accepted = false;
    has_reply_ = true;
    if (task != info_.name) {
      Refuse("this robot serves task '" + info_.name + "', not '" + task + "'");
      return;
    }
    if (faulted_) {
      Refuse("robot fault: " + fault_text_);
      return;
    }
    episode_running_ = false;
    has_sample_ = false;
    resetting_ = true;
    UpdateState();
    PublishStatus();
    Observation first;
    try {
      first = environment_.Reset(seed);
    } catch (const std::exception& e) {
      resetting_ = false;
      UpdateState();
      Refuse(std::string("reset failed: ") + e.what());
      return;
    }
    resetting_ = false;
    // The clock never goes back: a new episode starts one period after the
    // last stamp at the earliest (lock-step: at the wall clock if later).
    const std::int64_t floor = clock_ns_ + period_ns_;
    if (config_.mode == DdsRobotMode::kLockStep) {
      clock_ns_ = std::max(floor, WallNs());
    } else {
      AdvanceClock(SteadyNs());
      clock_ns_ = std::max(floor, clock_ns_);
    }
    seed_ = seed;
    step_ = 0;
    first_stamp_ns_ = clock_ns_;
    stamp_ns_ = first_stamp_ns_;
    last_ = StepResult{first, EpisodeStatus::kRunning};
    status_code_ = 0;
    message_.clear();
    episode_running_ = true;
    controller_seen_ = dds::AliveWriters(heartbeat_reader_) > 0;
    has_command_ = false;
    held_count_ = 0;
    ++summary_.resets_accepted;
    reply_.accepted = true;
    reply_.message = kNoText;
    reply_.start_position_object = ToPoint(first.p_object_ee);
    reply_.first_stamp = dds::ToStamp(first_stamp_ns_);
    reply_writer_.Write(&reply_);
    UpdateState();
    has_sample_ = true;
    const std::int64_t now = SteadyNs();
    next_tick_ns_ = now + RealPeriodNs();
    PublishSample(now);
  }

  void Refuse(const std::string& why) {
    reply_message_ = why;
    reply_.message = reply_message_.data();
    reply_writer_.Write(&reply_);
    ++summary_.resets_refused;
  }

  // --- commands and steps ---------------------------------------------------

  void TakeCommands(std::int64_t now) {
    while (cmd_reader_.Take(&command_.value()) == 1) {
      const auto& c = command_.value();
      if (frozen_ || !episode_running_) {
        ++summary_.commands_ignored;
        continue;
      }
      if (held_count_ == kDelayedCommands) {  // full: drop the oldest
        held_first_ = (held_first_ + 1) % kDelayedCommands;
        --held_count_;
      }
      HeldCommand& h = held_[(held_first_ + held_count_) % kDelayedCommands];
      ++held_count_;
      h.due_ns = now + delay_ns_;
      h.stamp_ns = dds::ToNanoseconds(c.header.stamp);
      h.v = Eigen::Vector3d(c.twist.linear.x, c.twist.linear.y, c.twist.linear.z);
    }
  }

  // Pops the oldest held command that is due into *out.
  bool PopDueCommand(std::int64_t now, HeldCommand* out) {
    if (held_count_ == 0 || held_[held_first_].due_ns > now) return false;
    *out = held_[held_first_];
    held_first_ = (held_first_ + 1) % kDelayedCommands;
    --held_count_;
    return true;
  }

  void StepLockStep(std::int64_t now) {
    HeldCommand c;
    while (PopDueCommand(now, &c)) {
      if (!episode_running_ || frozen_ || c.stamp_ns != stamp_ns_) {
        ++summary_.commands_ignored;
        continue;
      }
      // Stamps on the period grid of the episode: exact, never drifting.
      Step(c.v, first_stamp_ns_ + static_cast<std::int64_t>(step_ + 1) * period_ns_);
      PublishSample(now);
      ApplyDueFaults();
    }
  }

  void TickRealTime(std::int64_t now) {
    // Ticks keep their phase; after a stall the schedule restarts from now.
    next_tick_ns_ += RealPeriodNs();
    if (next_tick_ns_ <= now) next_tick_ns_ = now + RealPeriodNs();
    HeldCommand c;
    while (PopDueCommand(now, &c)) {
      command_v_ = c.v;
      command_at_ns_ = RobotTimeAt(c.due_ns);
      has_command_ = true;
    }
    if (!episode_running_ || frozen_) return;
    const std::int64_t watchdog_ns = std::llround(config_.watchdog.count() * 1e9);
    const bool fresh = has_command_ && clock_ns_ - command_at_ns_ <= watchdog_ns;
    Step(fresh ? command_v_ : Eigen::Vector3d::Zero(), std::max(clock_ns_, stamp_ns_ + 1));
    PublishSample(now);
    ApplyDueFaults();
  }

  void Step(const Eigen::Vector3d& v, std::int64_t stamp_ns) {
    last_ = environment_.Step(v);
    ++summary_.steps;
    ++step_;
    stamp_ns_ = stamp_ns;
    clock_ns_ = std::max(clock_ns_, stamp_ns_);
    status_code_ = StatusCode(last_.status);
    if (last_.status != EpisodeStatus::kRunning) {
      episode_running_ = false;
      if (last_.status == EpisodeStatus::kSimulationError ||
          last_.status == EpisodeStatus::kAborted) {
        message_ = environment_.FailureMessage();  // allocates: once, at the episode's end
      }
      UpdateState();
    }
  }

  // Ends the running episode as aborted without stepping: the same step and
  // observation, one period later on the robot clock.
  void EndAborted(const char* why) {
    episode_running_ = false;
    status_code_ = kStatusAborted;
    message_.assign(why);
    stamp_ns_ += period_ns_;
    clock_ns_ = std::max(clock_ns_, stamp_ns_);
    UpdateState();
  }

  // --- publishing -------------------------------------------------------------

  void PublishSample(std::int64_t now) {
    last_publish_ns_ = now;
    if (dropping_ || frozen_ || !has_sample_) return;
    const Observation& o = last_.observation;
    const builtin_interfaces_msg_dds__Time_ stamp = dds::ToStamp(stamp_ns_);
    pose_.header.stamp = stamp;
    pose_.header.frame_id = kObjectFrame;
    pose_.pose.position = ToPoint(o.p_object_ee);
    pose_.pose.orientation = {0.0, 0.0, 0.0, 1.0};
    wrench_.header.stamp = stamp;
    wrench_.header.frame_id = kWorldFrame;
    wrench_.wrench.force = ToVector(o.f_world_wrist);
    wrench_.wrench.torque = ToVector(o.tau_world_wrist);
    state_.header.stamp = stamp;
    state_.header.frame_id = kObjectFrame;
    state_.episode_seed = seed_;
    state_.step = step_;
    state_.progress = o.object_joint;
    state_.progress_velocity = o.object_joint_velocity;
    state_.auxiliary = o.auxiliary_joint;
    state_.ee_position_world = ToPoint(o.p_world_ee);
    state_.status = status_code_;
    state_.message = message_.data();
    // episode_state last: a reader that has it has the whole sample's stamp.
    pose_writer_.Write(&pose_);
    wrench_writer_.Write(&wrench_);
    state_writer_.Write(&state_);
  }

  void UpdateState() {
    std::uint8_t state = kStateReady;
    if (faulted_) {
      state = kStateFault;
    } else if (resetting_) {
      state = kStateResetting;
    } else if (episode_running_) {
      state = kStateInEpisode;
    }
    if (state != robot_state_) status_changed_ = true;
    robot_state_ = state;
  }

  void PublishStatus() {
    last_status_ns_ = SteadyNs();
    status_changed_ = false;
    status_ = {};
    status_.header.stamp = dds::ToStamp(clock_ns_);
    status_.header.frame_id = kNoText;
    status_.protocol_version = dds::kProtocolVersion;
    status_.state = robot_state_;
    status_.fault = fault_text_.data();
    status_.task = const_cast<char*>(info_.name.c_str());
    status_.control_rate_hz = 1.0 / info_.control_period.count();
    status_.horizon = static_cast<std::uint32_t>(info_.horizon);
    status_.success_threshold = info_.success_threshold;
    status_.progress_unit = const_cast<char*>(info_.progress_unit.c_str());
    status_.mode = config_.mode == DdsRobotMode::kLockStep ? 1 : 0;
    status_writer_.Write(&status_);
  }

  const DdsRobotServerConfig& config_;
  Environment& environment_;
  const EnvironmentInfo& info_;
  const std::int64_t period_ns_;

  // The participant first, so that it outlives (and is deleted after) the
  // entities below.
  dds::Participant participant_;
  dds::ProtocolTopics topics_;
  dds::Reader cmd_reader_, request_reader_, heartbeat_reader_, fault_reader_;
  dds::Writer pose_writer_, wrench_writer_, state_writer_, reply_writer_, status_writer_;
  dds::WaitSet waitset_;

  // Samples taken (Cyclone owns their strings) and written (ours).
  dds::OwnedSample<geometry_msgs_msg_dds__TwistStamped_> command_;
  dds::OwnedSample<boptgmm_msgs_msg_dds__ResetRequest_> request_;
  dds::OwnedSample<boptgmm_msgs_msg_dds__Heartbeat_> heartbeat_;
  dds::OwnedSample<boptgmm_msgs_msg_dds__FaultInjection_> fault_;
  geometry_msgs_msg_dds__PoseStamped_ pose_{};
  geometry_msgs_msg_dds__WrenchStamped_ wrench_{};
  boptgmm_msgs_msg_dds__EpisodeState_ state_{};
  boptgmm_msgs_msg_dds__ResetReply_ reply_{};
  boptgmm_msgs_msg_dds__RobotStatus_ status_{};
  bool has_reply_ = false;
  std::string reply_message_;

  // The robot clock (ns since the epoch) and the steady/wall origins.
  std::int64_t clock_ns_ = 0;
  std::int64_t steady_origin_ns_ = 0;
  std::int64_t wall_origin_ns_ = 0;

  // The episode.
  bool episode_running_ = false;
  bool resetting_ = false;
  bool has_sample_ = false;  // last_ holds a sample of the current or last episode
  bool controller_seen_ = false;
  std::uint64_t seed_ = 0;
  std::uint32_t step_ = 0;
  std::int64_t first_stamp_ns_ = 0;
  std::int64_t stamp_ns_ = 0;  // the newest sample's stamp
  StepResult last_;
  std::uint8_t status_code_ = 0;
  std::string message_;

  // Real time: the schedule and the newest command (robot time it arrived).
  std::int64_t next_tick_ns_ = 0;
  bool has_command_ = false;
  Eigen::Vector3d command_v_ = Eigen::Vector3d::Zero();
  std::int64_t command_at_ns_ = 0;

  // Commands waiting to take effect (a ring).
  std::array<HeldCommand, kDelayedCommands> held_{};
  std::size_t held_first_ = 0;
  std::size_t held_count_ = 0;

  // Faults.
  std::array<PendingFault, kMaxFaults> pending_{};
  bool dropping_ = false;
  std::int64_t drop_until_ns_ = 0;
  bool frozen_ = false;
  std::int64_t freeze_until_ns_ = 0;  // 0: until cleared
  std::int64_t delay_ns_ = 0;
  bool faulted_ = false;
  std::string fault_text_;

  // robot_status.
  std::uint8_t robot_state_ = kStateReady;
  bool status_changed_ = true;
  std::int64_t last_status_ns_ = 0;
  std::int64_t last_publish_ns_ = 0;

  DdsRobotServerSummary summary_;
};

}  // namespace

const char* ToString(DdsRobotMode mode) {
  return mode == DdsRobotMode::kRealTime ? "real-time" : "lock-step";
}

bool DdsRobotServerConfig::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (domain_id < 0 || domain_id > 232) {
    return fail("domain_id must be in 0..232, got " + std::to_string(domain_id));
  }
  if (!dds::IsValidNamespace(robot_namespace, error)) return false;
  if (mode != DdsRobotMode::kRealTime && mode != DdsRobotMode::kLockStep) {
    return fail("mode must be real-time or lock-step, got " +
                std::to_string(static_cast<int>(mode)));
  }
  if (!(time_scale > 0.0 && time_scale <= 100.0)) {
    return fail("time_scale must be in (0, 100], got " + std::to_string(time_scale));
  }
  if (!(watchdog.count() > 0.0) || !std::isfinite(watchdog.count())) {
    return fail("watchdog must be finite and > 0 s, got " + std::to_string(watchdog.count()));
  }
  if (faults.size() > kMaxFaults) {
    return fail("at most " + std::to_string(kMaxFaults) + " faults, got " +
                std::to_string(faults.size()));
  }
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const RobotFaultInjection& fault = faults[i];
    const auto kind = static_cast<int>(fault.kind);
    if (kind < 1 || kind > 6) {
      return fail("faults[" + std::to_string(i) + "].kind must be 1..6, got " +
                  std::to_string(kind));
    }
    if (fault.duration_ms > kMaxFaultMilliseconds) {
      return fail("faults[" + std::to_string(i) + "].duration_ms must be <= " +
                  std::to_string(kMaxFaultMilliseconds) + ", got " +
                  std::to_string(fault.duration_ms));
    }
  }
  return true;
}

DdsRobotServerSummary ServeEnvironmentOverDds(const DdsRobotServerConfig& config,
                                              Environment& environment, const StopRequest& stop,
                                              const std::function<void()>& on_ready) {
  std::string error;
  if (!config.IsValid(&error)) throw InvalidArgument("invalid DDS robot server config: " + error);
  if (!environment.info().IsValid(&error)) {
    throw InvalidArgument("the served environment's info is invalid: " + error);
  }
  RobotServer server(config, environment);
  return server.Run(stop, on_ready);
}

}  // namespace boptgmm
