// The optimiser side of the robot protocol (docs/robots.md): an Environment
// per robot cell that resets the robot over DDS and runs one control period
// per state sample, and the factory that makes one per namespace.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <dds/dds.h>

#include "boptgmm/adapters/dds/dds_robot.h"
#include "boptgmm/adapters/dds/dds_error.h"
#include "dds_entities.h"

namespace boptgmm {
namespace {

using SteadyClock = std::chrono::steady_clock;
using Seconds = std::chrono::duration<double>;

using TwistStamped = geometry_msgs_msg_dds__TwistStamped_;
using PoseStamped = geometry_msgs_msg_dds__PoseStamped_;
using WrenchStamped = geometry_msgs_msg_dds__WrenchStamped_;
using EpisodeStateSample = boptgmm_msgs_msg_dds__EpisodeState_;
using ResetRequestSample = boptgmm_msgs_msg_dds__ResetRequest_;
using ResetReplySample = boptgmm_msgs_msg_dds__ResetReply_;
using RobotStatusSample = boptgmm_msgs_msg_dds__RobotStatus_;
using HeartbeatSample = boptgmm_msgs_msg_dds__Heartbeat_;

using dds::kProtocolVersion;
// robot_status.state
constexpr std::uint8_t kRobotFault = 3;
// episode_state.status
constexpr std::uint8_t kStateRunning = 0;
constexpr std::uint8_t kStateSuccess = 1;
constexpr std::uint8_t kStateHorizon = 2;
constexpr std::uint8_t kStateLeftWorkspace = 3;
constexpr std::uint8_t kStateSimulationError = 4;
constexpr std::uint8_t kStateAborted = 5;

constexpr auto kHeartbeatPeriod = std::chrono::milliseconds(100);

// Reset request ids, unique across the environments of this process and
// across processes that follow one another (they start at the wall clock in
// ns): a robot answers a request id it has seen with its old reply, so an
// environment made after an abort must not reuse its predecessor's ids.
std::uint64_t NextRequestId() {
  static std::atomic<std::uint64_t> next{static_cast<std::uint64_t>(dds_time())};
  return next.fetch_add(1, std::memory_order_relaxed);
}

std::string SecondsText(Seconds value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", value.count());
  return text;
}

std::string Exact(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

// A string member of a sample that Cyclone's take may reuse: it reallocates
// only when the incoming text is longer than the text already there, so
// filling it up front keeps the steady state free of reallocation.
char* ReusableString(std::size_t capacity) {
  char* text = dds_string_alloc(capacity);
  std::memset(text, 'x', capacity);
  text[capacity] = '\0';
  return text;
}

// A topic's own name (after the namespace): a ROS 2 relative name, the
// same tokens as a namespace but neither empty nor starting with '/'.
bool IsTopicName(const std::string& name) {
  return !name.empty() && name.front() != '/' && dds::IsValidNamespace(name, nullptr);
}

// Every entity of one environment, deleted with its participant (members
// are destroyed in reverse order: endpoints before their topics).
struct Entities {
  Entities(const DdsRobotConfig& config, const std::string& name_space)
      : participant(config.domain_id, config.cyclone_config),
        cmd_twist_topic(Make(geometry_msgs_msg_dds__TwistStamped__desc, name_space,
                             config.topics.cmd_twist, dds::CommandQos())),
        reset_request_topic(Make(boptgmm_msgs_msg_dds__ResetRequest__desc, name_space,
                                 config.topics.reset_request, dds::ControlQos())),
        heartbeat_topic(Make(boptgmm_msgs_msg_dds__Heartbeat__desc, name_space,
                             config.topics.heartbeat, dds::HeartbeatQos())),
        ee_pose_topic(Make(geometry_msgs_msg_dds__PoseStamped__desc, name_space,
                           config.topics.ee_pose, dds::StateQos())),
        wrench_topic(Make(geometry_msgs_msg_dds__WrenchStamped__desc, name_space,
                          config.topics.wrench, dds::StateQos())),
        episode_state_topic(Make(boptgmm_msgs_msg_dds__EpisodeState__desc, name_space,
                                 config.topics.episode_state, dds::StateQos())),
        reset_reply_topic(Make(boptgmm_msgs_msg_dds__ResetReply__desc, name_space,
                               config.topics.reset_reply, dds::ControlQos())),
        robot_status_topic(Make(boptgmm_msgs_msg_dds__RobotStatus__desc, name_space,
                                config.topics.robot_status, dds::StatusQos())),
        cmd_twist(participant, cmd_twist_topic, dds::CommandQos()),
        reset_request(participant, reset_request_topic, dds::ControlQos()),
        ee_pose(participant, ee_pose_topic, dds::StateQos()),
        wrench(participant, wrench_topic, dds::StateQos()),
        episode_state(participant, episode_state_topic, dds::StateQos()),
        reset_reply(participant, reset_reply_topic, dds::ControlQos()),
        robot_status(participant, robot_status_topic, dds::StatusQos()) {}

  dds::Topic Make(const dds_topic_descriptor_t& type, const std::string& name_space,
                  const std::string& name, const dds::Qos& qos) const {
    return dds::Topic(participant, type, dds::TopicName(name_space, name), qos);
  }

  dds::Participant participant;
  dds::Topic cmd_twist_topic;
  dds::Topic reset_request_topic;
  dds::Topic heartbeat_topic;
  dds::Topic ee_pose_topic;
  dds::Topic wrench_topic;
  dds::Topic episode_state_topic;
  dds::Topic reset_reply_topic;
  dds::Topic robot_status_topic;
  dds::Writer cmd_twist;
  dds::Writer reset_request;
  dds::Reader ee_pose;
  dds::Reader wrench;
  dds::Reader episode_state;
  dds::Reader reset_reply;
  dds::Reader robot_status;
  std::optional<dds::Writer> heartbeat;  // only while active
  dds::Entity publications;              // DCPSPublication, only while configuring
  dds::Entity waitset;
  dds::Entity halt_guard;
};

// What the waitset says woke it.
enum Wake : dds_attach_t {
  kWakeHalt = 1,
  kWakeEePose,
  kWakeWrench,
  kWakeEpisodeState,
  kWakeResetReply,
  kWakeRobotStatusData,
  kWakeRobotLiveliness,
  kWakePublications,
};

class DdsEnvironment final : public Environment {
 public:
  DdsEnvironment(const DdsRobotConfig& config, std::string name_space, EnvironmentInfo info)
      : config_(config), namespace_(std::move(name_space)), info_(std::move(info)) {
    period_ = info_.control_period.count();
    InitSamples();
  }

  ~DdsEnvironment() override {
    StopHeartbeat();
    entities_.reset();  // deletes every entity before the samples they filled
    FreeSamples();
  }

 private:
  // ---- lifecycle ---------------------------------------------------------

  void DoConfigure() override {
    // Cyclone's own refusals (DdsError) name the topic and domain already;
    // they become this adapter's error with the robot named.
    std::unique_ptr<Entities> entities;
    try {
      entities = std::make_unique<Entities>(config_, namespace_);
    } catch (const DdsError& error) {
      throw DdsRobotError("robot " + namespace_ + ": " + error.what());
    }
    Entities& e = *entities;
    const dds_entity_t pp = e.participant.get();
    e.publications = dds::Entity(
        Check(dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
              "create a DCPSPublication reader"));
    e.waitset = dds::Entity(Check(dds_create_waitset(pp), "create a waitset"));
    e.halt_guard = dds::Entity(Check(dds_create_guardcondition(pp), "create a guard condition"));
    Attach(e, e.halt_guard.get(), kWakeHalt);
    AttachData(e, e.ee_pose.get(), kWakeEePose);
    AttachData(e, e.wrench.get(), kWakeWrench);
    AttachData(e, e.episode_state.get(), kWakeEpisodeState);
    AttachData(e, e.reset_reply.get(), kWakeResetReply);
    AttachData(e, e.robot_status.get(), kWakeRobotStatusData);
    AttachData(e, e.publications.get(), kWakePublications);
    // The reader itself triggers when its robot_status writer's liveliness
    // changes (the robot process gone, the network down).
    Check(dds_set_status_mask(e.robot_status.get(), DDS_LIVELINESS_CHANGED_STATUS),
          "enable liveliness status on robot_status");
    Attach(e, e.robot_status.get(), kWakeRobotLiveliness);
    entities_ = std::move(entities);
    try {
      Connect();
      RefuseSecondController();
    } catch (...) {
      entities_.reset();
      throw;
    }
    // Discovery data matters only for Configure's messages; left attached
    // it would wake every episode's waits.
    entities_->publications = dds::Entity();
  }

  void DoActivate() override {
    Entities& e = *entities_;
    try {
      e.heartbeat.emplace(e.participant, e.heartbeat_topic, dds::HeartbeatQos());
    } catch (const DdsError& error) {
      throw DdsRobotError("robot " + namespace_ + ": " + error.what());
    }
    StartHeartbeat();
  }

  void DoDeactivate() noexcept override {
    StopHeartbeat();
    // The robot sees the heartbeat writer's liveliness end.
    if (entities_) entities_->heartbeat.reset();
  }

  void DoHalt() noexcept override {
    const dds_entity_t writer = cmd_writer_.load(std::memory_order_acquire);
    if (writer != 0) {
      const std::lock_guard<std::mutex> lock(halt_mutex_);
      // One nanosecond before the newest sample's stamp: a lock-step robot
      // steps only for a command of its newest stamp, so a halt between
      // steps (a success sensor's stop, then a reset mid-episode) does not
      // move it on past the optimiser's last observation; a real-time
      // robot takes it as its newest command, whatever the stamp.
      const std::int64_t answered = answered_stamp_.load(std::memory_order_acquire);
      halt_twist_.header.stamp = dds::ToStamp(std::max<std::int64_t>(0, answered - 1));
      (void)dds_write(writer, &halt_twist_);
    }
    const dds_entity_t guard = halt_guard_.load(std::memory_order_acquire);
    if (guard != 0) (void)dds_set_guardcondition(guard, true);
  }

  // ---- episodes ----------------------------------------------------------

  Observation DoReset(std::uint64_t episode_seed) override {
    failure_[0] = '\0';
    (void)dds_set_guardcondition(entities_->halt_guard.get(), false);
    // A robot that went away since the last episode (a crash, a restart) is
    // waited for again as Configure does, and one lost during the reset is
    // asked again: the reset is a function of the seed alone, so a
    // restarted robot gives the same episode.
    constexpr int kAttempts = 3;
    for (int attempt = 1;; ++attempt) {
      if (RobotLost()) Connect();
      if (TryReset(episode_seed)) break;
      if (attempt == kAttempts) {
        throw DdsRobotError("robot " + namespace_ + " went away during " +
                            std::to_string(kAttempts) + " resets in a row for episode seed " +
                            std::to_string(episode_seed) + ": " + failure_);
      }
    }
    const char* bad = NonFiniteField();
    if (bad != nullptr) {
      throw DdsRobotError("robot " + namespace_ + " sent a non-finite " + bad +
                          " in the first state of episode seed " + std::to_string(episode_seed));
    }
    first_step_ = state_.step;
    Observation first = ObservationOfSample();
    first.time = Seconds(0.0);
    if (state_.status != kStateRunning) {
      throw DdsRobotError("robot " + namespace_ + " started episode seed " +
                          std::to_string(episode_seed) + " with status " +
                          std::to_string(state_.status) + " instead of 0 (running)");
    }
    last_ = first;
    Answer();
    return first;
  }

  // Sends one reset request, then waits for its reply and the step-0
  // sample (stamped first_stamp on all three topics). False when the robot
  // was lost meanwhile; throws for a refusal, a fault, a timeout or a Halt.
  bool TryReset(std::uint64_t episode_seed) {
    Entities& e = *entities_;
    ResetStateBuffers();
    fault_seen_ = false;
    lost_seen_ = false;
    const std::uint64_t id = NextRequestId();
    episode_seed_ = episode_seed;
    ResetRequestSample request{};
    request.request_id = id;
    request.episode_seed = episode_seed;
    request.task = const_cast<char*>(info_.name.c_str());
    Check(dds_write(e.reset_request.get(), &request), "write " + Topic(config_.topics.reset_request));
    const std::string which = "reset request " + std::to_string(id) + " (episode seed " +
                              std::to_string(episode_seed) + ")";
    const auto stopped = [&] {
      if (halt_woke_) throw DdsRobotError("robot " + namespace_ + ": " + which + " stopped by Halt");
      if (fault_seen_) throw DdsRobotError(std::string(failure_) + " during " + which);
      return lost_seen_;
    };

    // The reply, up to reset_timeout (a person may be resetting the scene).
    const auto reply_deadline =
        SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(config_.reset_timeout);
    awaiting_reply_ = true;
    struct ReplyDone {
      bool* flag;
      ~ReplyDone() { *flag = false; }
    } reply_done{&awaiting_reply_};
    while (!TakeReply(id, episode_seed)) {
      const int woke = Wait(reply_deadline);
      // State published before the reply (a real-time robot holding still)
      // is taken so that it does not keep the waitset awake.
      (void)TakeCompleteSample();
      if (stopped()) return false;
      if (woke < 0) {
        throw DdsRobotError("robot " + namespace_ + " did not answer " + which + " on " +
                            Where(config_.topics.reset_reply,
                                  boptgmm_msgs_msg_dds__ResetReply__desc.m_typename) +
                            " within " + SecondsText(config_.reset_timeout) + " (--reset-timeout)");
      }
    }
    awaiting_reply_ = false;

    // The first state belongs to the reset: it shares reset_timeout (a
    // robot may hold its state back while it settles).
    answered_stamp_.store(first_stamp_ - 1, std::memory_order_release);
    while (!TakeCompleteSample()) {
      const int woke = Wait(reply_deadline);
      if (stopped()) return false;
      if (woke < 0) {
        throw DdsRobotError("robot " + namespace_ + " accepted " + which +
                            " but sent no complete first state (" + StampsText() + ") within " +
                            SecondsText(config_.reset_timeout) + " of the request (--reset-timeout)");
      }
    }
    return true;
  }

  StepResult DoStep(const Eigen::Vector3d& v_object_ee) noexcept override {
    Entities& e = *entities_;
    // A fault reported while the state kept coming (so no wait ran) still
    // ends the episode before the next command.
    TakeRobotStatus();
    if (fault_seen_ || lost_seen_) return Abort();
    twist_.header.stamp = dds::ToStamp(answered_stamp_.load(std::memory_order_relaxed));
    twist_.twist.linear.x = v_object_ee.x();
    twist_.twist.linear.y = v_object_ee.y();
    twist_.twist.linear.z = v_object_ee.z();
    const dds_return_t written = dds_write(e.cmd_twist.get(), &twist_);
    const auto write_returned = SteadyClock::now();
    RecordTiming(write_returned);
    if (written < 0) {
      std::snprintf(failure_, sizeof failure_, "cannot write %s to robot %s: %s",
                    config_.topics.cmd_twist.c_str(), namespace_.c_str(), dds_strretcode(written));
      return Abort();
    }
    // The robot has state_timeout to answer from the later of the state this
    // command answers and the command itself: a lock-step robot steps only
    // on the command, so time this side spent before writing it (a success
    // sensor's reference frames, a rendered sample) is not the robot's delay.
    const auto deadline = std::max(answered_arrival_, write_returned) +
        std::chrono::duration_cast<SteadyClock::duration>(config_.state_timeout);
    while (!TakeCompleteSample()) {
      const int woke = Wait(deadline);
      if (halt_woke_) {
        std::snprintf(failure_, sizeof failure_,
                      "halted: Environment::Halt (a stop request or a watchdog) while waiting "
                      "for robot %s's state after step %d",
                      namespace_.c_str(), steps_);
        return Abort();
      }
      if (lost_seen_ || fault_seen_) return Abort();
      if (woke < 0) {
        std::snprintf(failure_, sizeof failure_,
                      "stale state: robot %s sent no complete state for %g s after step %d "
                      "(--state-timeout; newest %s)",
                      namespace_.c_str(), config_.state_timeout.count(), steps_,
                      StampsText().c_str());
        return Abort();
      }
    }
    if (const char* bad = NonFiniteField()) {
      std::snprintf(failure_, sizeof failure_,
                    "robot %s sent a non-finite %s at step %u", namespace_.c_str(), bad,
                    static_cast<unsigned>(state_.step));
      return Abort();
    }
    last_ = ObservationOfSample();
    ++steps_;
    Answer();
    switch (state_.status) {
      case kStateRunning:
        return {last_, EpisodeStatus::kRunning};
      case kStateSuccess:
        return {last_, EpisodeStatus::kSuccess};
      case kStateHorizon:
        return {last_, EpisodeStatus::kHorizon};
      case kStateLeftWorkspace:
        return {last_, EpisodeStatus::kLeftWorkspace};
      case kStateSimulationError:
        std::snprintf(failure_, sizeof failure_, "robot %s: %s", namespace_.c_str(),
                      state_.message != nullptr ? state_.message : "");
        return {last_, EpisodeStatus::kSimulationError};
      case kStateAborted:
        std::snprintf(failure_, sizeof failure_, "robot %s aborted the episode: %s",
                      namespace_.c_str(), state_.message != nullptr ? state_.message : "");
        return Abort();
      default:
        std::snprintf(failure_, sizeof failure_,
                      "robot %s sent episode status %u, which protocol version %u does not know",
                      namespace_.c_str(), static_cast<unsigned>(state_.status), kProtocolVersion);
        return Abort();
    }
  }

  std::string DoFailureMessage() const override { return failure_; }
  const EnvironmentInfo& DoInfo() const override { return info_; }

  // ---- configure ---------------------------------------------------------

  std::string Topic(const std::string& name) const {
    return dds::TopicName(namespace_, name);
  }

  std::string Where(const std::string& name, const char* type) const {
    return "DDS domain " + std::to_string(config_.domain_id) + " at " + Topic(name) + " (type " +
           type + ")";
  }

  dds_return_t Check(dds_return_t rc, const std::string& what) const {
    if (rc < 0) {
      throw DdsRobotError("robot " + namespace_ + " on DDS domain " +
                          std::to_string(config_.domain_id) + ": cannot " + what + ": " +
                          dds_strretcode(rc));
    }
    return rc;
  }

  void Attach(Entities& e, dds_entity_t entity, Wake token) const {
    Check(dds_waitset_attach(e.waitset.get(), entity, static_cast<dds_attach_t>(token)),
          "attach to a waitset");
  }

  void AttachData(Entities& e, dds_entity_t reader, Wake token) const {
    const dds_entity_t condition = dds_create_readcondition(reader, DDS_ANY_STATE);
    Check(condition, "create a read condition");
    Attach(e, condition, token);
  }

  // Waits for a live robot_status and checks what it reports.
  void AwaitRobot() {
    const auto deadline =
        SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(config_.robot_timeout);
    const Entities& e = *entities_;
    for (;;) {
      ScanPublications();
      void* buffer[1] = {&status_};
      dds_sample_info_t info{};
      while (dds_take(e.robot_status.get(), buffer, &info, 1, 1) > 0) {
        if (info.valid_data && info.instance_state == DDS_IST_ALIVE) {
          CheckRobotStatus();
          RememberRobot(info.publication_handle);
          return;
        }
      }
      if (Wait(deadline) < 0) break;
      if (halt_woke_) {
        throw DdsRobotError("robot " + namespace_ + ": stopped by Halt while waiting for it");
      }
      // A robot publishing state while idle must not keep the waitset awake.
      (void)TakeCompleteSample();
    }
    ScanPublications();
    std::string message = "no robot answered on " +
                          Where(config_.topics.robot_status,
                                boptgmm_msgs_msg_dds__RobotStatus__desc.m_typename) +
                          " within " + SecondsText(config_.robot_timeout) + "; ";
    std::vector<std::string> elsewhere;
    const std::string suffix = "/" + config_.topics.robot_status;
    for (const auto& [topic, types] : publications_) {
      if (topic.size() > suffix.size() && topic.rfind("rt/", 0) == 0 &&
          topic.compare(topic.size() - suffix.size(), suffix.size(), suffix) == 0 &&
          topic != Topic(config_.topics.robot_status)) {
        elsewhere.push_back(topic.substr(3, topic.size() - 3 - suffix.size()));
      }
    }
    if (!elsewhere.empty()) {
      std::string list;
      for (const std::string& ns : elsewhere) list += (list.empty() ? "" : ", ") + ns;
      message += "robots answer on that domain under the namespace(s) " + list +
                 ": check --robots (this run looks for '" + namespace_ + "')";
    } else if (!publications_.empty()) {
      message += "other DDS publications are seen on that domain but no robot_status: is the "
                 "robot driver running, and is it a bopt-gmm robot (docs/robots.md)?";
    } else {
      message += "nothing at all is published on that domain: is the robot running, on domain " +
                 std::to_string(config_.domain_id) +
                 " (--dds-domain), and reachable with this Cyclone configuration (--dds-config)?";
    }
    throw DdsRobotError(message);
  }

  void CheckRobotStatus() const {
    const RobotStatusSample& s = status_;
    const std::string who = "robot at " + Topic(config_.topics.robot_status) +
                            " (DDS domain " + std::to_string(config_.domain_id) + ")";
    if (s.protocol_version != kProtocolVersion) {
      throw DdsRobotError(who + " speaks protocol version " + std::to_string(s.protocol_version) +
                          ", this optimiser version " + std::to_string(kProtocolVersion));
    }
    if (s.state == kRobotFault) {
      throw DdsRobotError(who + " reports a fault: " + (s.fault != nullptr ? s.fault : ""));
    }
    const std::string task = s.task != nullptr ? s.task : "";
    if (task != info_.name) {
      throw DdsRobotError(who + " serves task '" + task + "', this run needs '" + info_.name + "'");
    }
    const double expected_rate = 1.0 / period_;
    if (!(std::abs(s.control_rate_hz - expected_rate) <= 1e-9 * expected_rate)) {
      throw DdsRobotError(who + " runs at " + Exact(s.control_rate_hz) +
                          " Hz, this run needs " + Exact(expected_rate) + " Hz");
    }
    if (static_cast<long long>(s.horizon) != info_.horizon) {
      throw DdsRobotError(who + " has a horizon of " + std::to_string(s.horizon) +
                          " steps, this run needs " + std::to_string(info_.horizon));
    }
    if (s.success_threshold != info_.success_threshold) {
      throw DdsRobotError(who + " has success threshold " + Exact(s.success_threshold) +
                          ", this run needs " + Exact(info_.success_threshold));
    }
    const std::string unit = s.progress_unit != nullptr ? s.progress_unit : "";
    if (unit != info_.progress_unit) {
      throw DdsRobotError(who + " measures progress in '" + unit + "', this run in '" +
                          info_.progress_unit + "'");
    }
  }

  // Refuses a cell that another controller drives already: a live
  // heartbeat writer of another participant on the cell's heartbeat topic
  // (this environment's own writer starts only in Activate). Two
  // controllers would command one arm, each stepping the other's episode.
  // A controller killed a moment ago keeps a live writer until its 1 s
  // lease ends, so a live one is watched that long before refusing.
  void RefuseSecondController() {
    Entities& e = *entities_;
    dds::Reader beats(e.participant, e.heartbeat_topic, dds::HeartbeatQos());
    const auto now = [] { return SteadyClock::now(); };
    // Its writer is discovered with the robot's endpoints, or very soon after.
    const auto discovery_end = now() + std::chrono::milliseconds(300);
    dds_instance_handle_t handle = 0;
    while (dds_get_matched_publications(beats.get(), &handle, 1) == 0 && now() < discovery_end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (dds_get_matched_publications(beats.get(), &handle, 1) <= 0) return;
    const auto lease_end = now() + std::chrono::milliseconds(1500);
    while (dds::AliveWriters(beats) > 0 && now() < lease_end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (dds::AliveWriters(beats) <= 0) return;
    std::string who = "another controller";
    dds::OwnedSample<boptgmm_msgs_msg_dds__Heartbeat_> beat(boptgmm_msgs_msg_dds__Heartbeat__desc);
    if (beats.Take(&beat.value()) == 1 && beat.value().controller != nullptr &&
        beat.value().controller[0] != '\0') {
      who = "another controller ('" + std::string(beat.value().controller) + "')";
    }
    throw DdsRobotError(who + " is driving robot " + namespace_ + " on DDS domain " +
                        std::to_string(config_.domain_id) + ": its heartbeat is live on " +
                        Topic(config_.topics.heartbeat) +
                        "; stop it first (two controllers must never command one arm)");
  }

  // Reads DCPSPublication into publications_ and refuses a writer of one of
  // the robot's topics whose type is not ours.
  void ScanPublications() {
    const Entities& e = *entities_;
    if (!e.publications) return;  // deleted after Configure
    void* buffer[16] = {};
    dds_sample_info_t infos[16];
    // This environment's own writers are no robot's.
    dds_guid_t own{};
    Check(dds_get_guid(e.participant.get(), &own), "read the participant's GUID");
    for (;;) {
      const dds_return_t n = dds_take(e.publications.get(), buffer, infos, 16, 16);
      if (n <= 0) break;
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* endpoint = static_cast<const dds_builtintopic_endpoint_t*>(buffer[i]);
        if (std::memcmp(&endpoint->participant_key, &own, sizeof own) == 0) continue;
        publications_[endpoint->topic_name].insert(endpoint->type_name);
      }
      dds_return_loan(e.publications.get(), buffer, n);
    }
    const std::pair<const std::string*, const char*> robot_topics[] = {
        {&config_.topics.robot_status, boptgmm_msgs_msg_dds__RobotStatus__desc.m_typename},
        {&config_.topics.ee_pose, geometry_msgs_msg_dds__PoseStamped__desc.m_typename},
        {&config_.topics.wrench, geometry_msgs_msg_dds__WrenchStamped__desc.m_typename},
        {&config_.topics.episode_state, boptgmm_msgs_msg_dds__EpisodeState__desc.m_typename},
        {&config_.topics.reset_reply, boptgmm_msgs_msg_dds__ResetReply__desc.m_typename},
    };
    for (const auto& [name, type] : robot_topics) {
      const auto found = publications_.find(Topic(*name));
      if (found == publications_.end()) continue;
      for (const std::string& seen : found->second) {
        if (seen != type) {
          throw DdsRobotError("type mismatch on DDS domain " + std::to_string(config_.domain_id) +
                              " at " + Topic(*name) + ": the robot publishes type '" + seen +
                              "', this optimiser reads '" + type +
                              "' (the robot driver must use the types of docs/robots.md)");
        }
      }
    }
  }

  // The participant behind the robot_status sample just taken: only its
  // endpoints count as matched (a robot that crashed a moment ago lingers
  // in discovery until its lease ends).
  void RememberRobot(dds_instance_handle_t publication) {
    dds_builtintopic_endpoint_t* endpoint =
        dds_get_matched_publication_data(entities_->robot_status.get(), publication);
    if (endpoint == nullptr) {
      robot_known_ = false;  // gone again at once: AwaitMatches will find out
      return;
    }
    robot_participant_ = endpoint->participant_key;
    robot_writer_ = publication;
    robot_known_ = true;
    dds_builtintopic_free_endpoint(endpoint);
  }

  // True when one of the endpoints matched with `entity` belongs to the
  // robot's participant.
  bool MatchedWithRobot(dds_entity_t entity, bool writer) const {
    dds_instance_handle_t handles[16];
    const dds_return_t n = writer ? dds_get_matched_subscriptions(entity, handles, 16)
                                  : dds_get_matched_publications(entity, handles, 16);
    Check(n, "list matched endpoints");
    for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 16); ++i) {
      dds_builtintopic_endpoint_t* endpoint =
          writer ? dds_get_matched_subscription_data(entity, handles[i])
                 : dds_get_matched_publication_data(entity, handles[i]);
      if (endpoint == nullptr) continue;
      const bool robot = robot_known_ && std::memcmp(&endpoint->participant_key,
                                                     &robot_participant_,
                                                     sizeof robot_participant_) == 0;
      dds_builtintopic_free_endpoint(endpoint);
      if (robot) return true;
    }
    return false;
  }

  // Waits for a live robot whose endpoints all match ours (each step up to
  // robot_timeout); a robot that vanishes meanwhile is waited for again.
  void Connect() {
    awaiting_robot_ = true;
    struct Done {
      bool* flag;
      ~Done() { *flag = false; }
    } done{&awaiting_robot_};
    constexpr int kRounds = 3;
    for (int round = 1;; ++round) {
      AwaitRobot();
      if (AwaitMatches()) {
        lost_seen_ = false;
        return;
      }
      if (round == kRounds) {
        throw DdsRobotError("robot " + namespace_ + " on DDS domain " +
                            std::to_string(config_.domain_id) + " went away " +
                            std::to_string(kRounds) +
                            " times while connecting (is it restarting in a loop?)");
      }
    }
  }

  // Waits until the robot's endpoints match ours: a best-effort state
  // sample or a command written before the match would be lost. False
  // when the robot went away meanwhile.
  bool AwaitMatches() {
    const auto deadline =
        SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(config_.robot_timeout);
    const Entities& e = *entities_;
    struct Endpoint {
      dds_entity_t entity;
      bool writer;
      const std::string* name;
      const char* type;
    };
    const Endpoint endpoints[] = {
        {e.cmd_twist.get(), true, &config_.topics.cmd_twist,
         geometry_msgs_msg_dds__TwistStamped__desc.m_typename},
        {e.reset_request.get(), true, &config_.topics.reset_request,
         boptgmm_msgs_msg_dds__ResetRequest__desc.m_typename},
        {e.ee_pose.get(), false, &config_.topics.ee_pose,
         geometry_msgs_msg_dds__PoseStamped__desc.m_typename},
        {e.wrench.get(), false, &config_.topics.wrench,
         geometry_msgs_msg_dds__WrenchStamped__desc.m_typename},
        {e.episode_state.get(), false, &config_.topics.episode_state,
         boptgmm_msgs_msg_dds__EpisodeState__desc.m_typename},
        {e.reset_reply.get(), false, &config_.topics.reset_reply,
         boptgmm_msgs_msg_dds__ResetReply__desc.m_typename},
    };
    // Matching is not a waitset event here; discovery on a live network
    // takes milliseconds, so a short poll costs nothing (not real-time).
    for (;;) {
      const Endpoint* unmatched = nullptr;
      for (const Endpoint& endpoint : endpoints) {
        if (!MatchedWithRobot(endpoint.entity, endpoint.writer)) {
          unmatched = &endpoint;
          break;
        }
      }
      if (unmatched == nullptr) return true;
      if (!ReadLiveliness()) return false;
      ScanPublications();
      if (SteadyClock::now() >= deadline) {
        throw DdsRobotError(
            "robot " + namespace_ + " answers on " +
            Where(config_.topics.robot_status, boptgmm_msgs_msg_dds__RobotStatus__desc.m_typename) +
            " but does not " + (unmatched->writer ? "subscribe to " : "publish ") +
            Topic(*unmatched->name) + " (type " + unmatched->type + ") within " +
            SecondsText(config_.robot_timeout) +
            ": check the driver's topic names, types and QoS (docs/robots.md)");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  // ---- waiting and taking ------------------------------------------------

  // Blocks until something attached triggers or `deadline` passes; returns
  // -1 on timeout, otherwise the number of triggers. Handles robot_status
  // (fault, liveliness) itself, setting fault_seen_ / lost_seen_ and
  // failure_; sets halt_woke_ when the guard fired. No allocation.
  int Wait(SteadyClock::time_point deadline) noexcept {
    halt_woke_ = false;
    const auto now = SteadyClock::now();
    if (now >= deadline) return -1;
    const dds_duration_t timeout = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                       deadline - now).count();
    dds_attach_t woke[8];
    const dds_return_t n = dds_waitset_wait(entities_->waitset.get(), woke, 8, timeout);
    if (n <= 0) return n == 0 ? -1 : 0;
    for (dds_return_t i = 0; i < n && i < 8; ++i) {
      switch (woke[i]) {
        case kWakeHalt:
          halt_woke_ = true;
          break;
        case kWakeRobotStatusData:
          TakeRobotStatus();
          break;
        case kWakeRobotLiveliness:
          (void)ReadLiveliness();
          break;
        case kWakeResetReply:
          // A late reply to an abandoned request would keep the waitset awake.
          if (!awaiting_reply_) DrainReplies();
          break;
        default:
          break;
      }
    }
    return static_cast<int>(n);
  }

  void TakeRobotStatus() noexcept {
    // While connecting, AwaitRobot takes the status itself.
    if (awaiting_robot_) return;
    void* buffer[1] = {&status_};
    dds_sample_info_t info{};
    while (dds_take(entities_->robot_status.get(), buffer, &info, 1, 1) > 0) {
      if (!info.valid_data) continue;
      if (status_.state == kRobotFault && !fault_seen_) {
        fault_seen_ = true;
        std::snprintf(failure_, sizeof failure_, "robot %s reports a fault: %s",
                      namespace_.c_str(), status_.fault != nullptr ? status_.fault : "");
      }
    }
  }

  // Reads robot_status's liveliness changes. Outside Connect the robot
  // counts as lost (lost_seen_, failure_) when no writer is alive, when its
  // own writer lost liveliness, or when another writer came alive (the
  // driver restarted: the old one's lease may not have run out yet).
  // Returns whether any writer is alive.
  bool ReadLiveliness() noexcept {
    dds_liveliness_changed_status_t status{};
    if (dds_get_liveliness_changed_status(entities_->robot_status.get(), &status) < 0) return true;
    if (!awaiting_robot_ && !lost_seen_) {
      const bool ours = status.last_publication_handle == robot_writer_;
      const char* why = nullptr;
      if (status.alive_count == 0 || (status.not_alive_count_change > 0 && ours)) {
        why = "its robot_status writer on %s is no longer alive (the driver stopped or the "
              "network is down)";
      } else if (status.alive_count_change > 0 && !ours) {
        why = "another robot_status writer came alive on %s (the driver restarted)";
      }
      if (why != nullptr) {
        lost_seen_ = true;
        const int n = std::snprintf(failure_, sizeof failure_, "lost robot %s: ", namespace_.c_str());
        if (n > 0 && static_cast<std::size_t>(n) < sizeof failure_) {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
          std::snprintf(failure_ + n, sizeof failure_ - static_cast<std::size_t>(n), why,
                        Topic(config_.topics.robot_status).c_str());
#pragma GCC diagnostic pop
        }
      }
    }
    return status.alive_count > 0;
  }

  // True when the robot must be connected to again before a reset.
  bool RobotLost() noexcept {
    const bool alive = ReadLiveliness();
    return lost_seen_ || !alive;
  }

  // Takes whatever state arrived; true when the three topics now hold one
  // sample with equal stamps, newer than the one answered last.
  bool TakeCompleteSample() noexcept {
    const Entities& e = *entities_;
    dds_sample_info_t info{};
    const auto take = [&info](dds_entity_t reader, void* sample, bool* have) noexcept {
      void* buffer[1] = {sample};
      while (dds_take(reader, buffer, &info, 1, 1) > 0) {
        if (info.valid_data) *have = true;
      }
    };
    take(e.ee_pose.get(), &pose_, &have_pose_);
    take(e.wrench.get(), &wrench_, &have_wrench_);
    take(e.episode_state.get(), &state_, &have_state_);
    if (!have_pose_ || !have_wrench_ || !have_state_) return false;
    // A sample of another episode (the robot's last one, republished) is
    // never this episode's.
    if (state_.episode_seed != episode_seed_) return false;
    const std::int64_t stamp = dds::ToNanoseconds(state_.header.stamp);
    if (dds::ToNanoseconds(pose_.header.stamp) != stamp || dds::ToNanoseconds(wrench_.header.stamp) != stamp) {
      return false;
    }
    if (stamp <= answered_stamp_.load(std::memory_order_relaxed)) return false;
    sample_arrival_ = SteadyClock::now();
    sample_stamp_ = stamp;
    return true;
  }

  // The complete sample just taken becomes the one the next command answers.
  void Answer() noexcept {
    answered_stamp_.store(sample_stamp_, std::memory_order_release);
    answered_arrival_ = sample_arrival_;
  }

  void DrainReplies() noexcept {
    void* buffer[1] = {&reply_};
    dds_sample_info_t info{};
    while (dds_take(entities_->reset_reply.get(), buffer, &info, 1, 1) > 0) {
    }
  }

  bool TakeReply(std::uint64_t id, std::uint64_t seed) {
    const Entities& e = *entities_;
    void* buffer[1] = {&reply_};
    dds_sample_info_t info{};
    while (dds_take(e.reset_reply.get(), buffer, &info, 1, 1) > 0) {
      if (!info.valid_data || reply_.request_id != id) continue;  // an earlier request's
      if (!reply_.accepted) {
        throw DdsRobotError("robot " + namespace_ + " refused the reset for episode seed " +
                            std::to_string(seed) + ": " +
                            (reply_.message != nullptr ? reply_.message : ""));
      }
      first_stamp_ = dds::ToNanoseconds(reply_.first_stamp);
      return true;
    }
    return false;
  }

  std::string StampsText() const {
    const auto stamp = [](bool have, const builtin_interfaces_msg_dds__Time_& t) {
      return have ? std::to_string(dds::ToNanoseconds(t)) + " ns" : std::string("none");
    };
    return "stamps: ee_pose " + stamp(have_pose_, pose_.header.stamp) + ", wrench " +
           stamp(have_wrench_, wrench_.header.stamp) + ", episode_state " +
           stamp(have_state_, state_.header.stamp);
  }

  // The first non-finite field of the complete sample, or null. progress
  // and its velocity may be NaN (the robot cannot measure them), not Inf.
  const char* NonFiniteField() const noexcept {
    const auto& p = pose_.pose.position;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return "ee_pose.pose.position";
    }
    const auto& w = wrench_.wrench;
    if (!std::isfinite(w.force.x) || !std::isfinite(w.force.y) || !std::isfinite(w.force.z)) {
      return "wrench.wrench.force";
    }
    if (!std::isfinite(w.torque.x) || !std::isfinite(w.torque.y) || !std::isfinite(w.torque.z)) {
      return "wrench.wrench.torque";
    }
    const auto& q = state_.ee_position_world;
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) {
      return "episode_state.ee_position_world";
    }
    if (!std::isfinite(state_.auxiliary)) return "episode_state.auxiliary";
    if (std::isinf(state_.progress)) return "episode_state.progress";
    if (std::isinf(state_.progress_velocity)) return "episode_state.progress_velocity";
    return nullptr;
  }

  Observation ObservationOfSample() const noexcept {
    Observation o;
    const auto& p = pose_.pose.position;
    o.p_object_ee = Eigen::Vector3d(p.x, p.y, p.z);
    const auto& q = state_.ee_position_world;
    o.p_world_ee = Eigen::Vector3d(q.x, q.y, q.z);
    const auto& w = wrench_.wrench;
    o.f_world_wrist = Eigen::Vector3d(w.force.x, w.force.y, w.force.z);
    o.tau_world_wrist = Eigen::Vector3d(w.torque.x, w.torque.y, w.torque.z);
    o.object_joint = state_.progress;
    o.object_joint_velocity = state_.progress_velocity;
    o.auxiliary_joint = state_.auxiliary;
    const int steps = static_cast<int>(state_.step - first_step_);
    o.time = Seconds(steps * period_);
    return o;
  }

  StepResult Abort() noexcept {
    DoHalt();
    return {last_, EpisodeStatus::kAborted};
  }

  // ---- heartbeat -----------------------------------------------------------

  void StartHeartbeat() {
    {
      const std::lock_guard<std::mutex> lock(heartbeat_mutex_);
      heartbeat_stop_ = false;
    }
    const dds_entity_t writer = entities_->heartbeat->get();
    heartbeat_thread_ = std::thread([this, writer] {
      HeartbeatSample beat{};
      beat.header.frame_id = const_cast<char*>("");
      beat.controller = const_cast<char*>(config_.controller_name.c_str());
      std::unique_lock<std::mutex> lock(heartbeat_mutex_);
      while (!heartbeat_stop_) {
        beat.header.stamp = dds::ToStamp(dds_time());
        (void)dds_write(writer, &beat);
        ++beat.sequence;
        heartbeat_wake_.wait_for(lock, kHeartbeatPeriod, [this] { return heartbeat_stop_; });
      }
    });
    cmd_writer_.store(entities_->cmd_twist.get(), std::memory_order_release);
    halt_guard_.store(entities_->halt_guard.get(), std::memory_order_release);
  }

  void StopHeartbeat() noexcept {
    if (!heartbeat_thread_.joinable()) return;
    {
      const std::lock_guard<std::mutex> lock(heartbeat_mutex_);
      heartbeat_stop_ = true;
    }
    heartbeat_wake_.notify_all();
    heartbeat_thread_.join();
  }

  // ---- samples -------------------------------------------------------------

  void InitSamples() {
    twist_.header.frame_id = const_cast<char*>("object");
    halt_twist_.header.frame_id = const_cast<char*>("object");
    pose_.header.frame_id = ReusableString(32);
    wrench_.header.frame_id = ReusableString(32);
    state_.header.frame_id = ReusableString(32);
    state_.message = ReusableString(256);
    reply_.message = ReusableString(256);
    status_.header.frame_id = ReusableString(32);
    status_.fault = ReusableString(256);
    status_.task = ReusableString(32);
    status_.progress_unit = ReusableString(16);
  }

  void FreeSamples() noexcept {
    dds_sample_free(&pose_, &geometry_msgs_msg_dds__PoseStamped__desc, DDS_FREE_CONTENTS);
    dds_sample_free(&wrench_, &geometry_msgs_msg_dds__WrenchStamped__desc, DDS_FREE_CONTENTS);
    dds_sample_free(&state_, &boptgmm_msgs_msg_dds__EpisodeState__desc, DDS_FREE_CONTENTS);
    dds_sample_free(&reply_, &boptgmm_msgs_msg_dds__ResetReply__desc, DDS_FREE_CONTENTS);
    dds_sample_free(&status_, &boptgmm_msgs_msg_dds__RobotStatus__desc, DDS_FREE_CONTENTS);
  }

  void ResetStateBuffers() noexcept {
    have_pose_ = have_wrench_ = have_state_ = false;
    steps_ = 0;
  }

  void RecordTiming(SteadyClock::time_point write_returned) noexcept {
    DdsLoopTimings* timings = config_.timings;
    if (timings == nullptr || timings->samples.size() >= timings->samples.capacity()) return;
    timings->samples.push_back(DdsLoopTimings::Sample{
        .stamp_ns = answered_stamp_.load(std::memory_order_relaxed),
        .arrival_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          answered_arrival_.time_since_epoch()).count(),
        .written_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          write_returned.time_since_epoch()).count()});
  }

  const DdsRobotConfig config_;
  const std::string namespace_;
  const EnvironmentInfo info_;
  double period_ = 1.0 / 30.0;
  std::unique_ptr<Entities> entities_;

  // Written by DoStep, read by Halt on any thread.
  std::atomic<dds_entity_t> cmd_writer_{0};
  std::atomic<dds_entity_t> halt_guard_{0};
  std::atomic<std::int64_t> answered_stamp_{0};
  std::mutex halt_mutex_;
  TwistStamped halt_twist_{};

  // The episode, touched only by the owning thread.
  TwistStamped twist_{};
  PoseStamped pose_{};
  WrenchStamped wrench_{};
  EpisodeStateSample state_{};
  ResetReplySample reply_{};
  RobotStatusSample status_{};
  bool have_pose_ = false;
  bool have_wrench_ = false;
  bool have_state_ = false;
  std::int64_t sample_stamp_ = 0;
  SteadyClock::time_point sample_arrival_{};
  SteadyClock::time_point answered_arrival_{};
  std::int64_t first_stamp_ = 0;
  std::uint32_t first_step_ = 0;
  int steps_ = 0;
  std::uint64_t episode_seed_ = 0;  // the running episode's
  Observation last_;
  bool halt_woke_ = false;
  bool awaiting_reply_ = false;
  bool awaiting_robot_ = false;
  bool robot_known_ = false;
  dds_guid_t robot_participant_{};
  dds_instance_handle_t robot_writer_ = 0;  // the robot's robot_status writer
  bool fault_seen_ = false;
  bool lost_seen_ = false;
  char failure_[640] = "";
  std::map<std::string, std::set<std::string>> publications_;  // topic → types seen

  std::thread heartbeat_thread_;
  std::mutex heartbeat_mutex_;
  std::condition_variable heartbeat_wake_;
  bool heartbeat_stop_ = false;
};

class DdsEnvironmentFactory final : public EnvironmentFactory {
 public:
  explicit DdsEnvironmentFactory(const DdsRobotConfig& config) : config_(config) {
    std::string error;
    if (!config_.IsValid(&error)) throw InvalidArgument("DdsRobotConfig: " + error);
    info_ = config_.expected;
    info_.simulation_substeps = 0;
    info_.scene_reset_by_operator = config_.scene_reset_by_operator;
    info_.halt_on_stop = true;
  }

 private:
  std::unique_ptr<Environment> DoCreateForCell(int cell) const override {
    const auto n = static_cast<int>(config_.namespaces.size());
    return std::make_unique<DdsEnvironment>(
        config_, config_.namespaces[static_cast<std::size_t>(cell % n)], info_);
  }
  std::unique_ptr<Environment> DoCreate() const override { return DoCreateForCell(0); }
  int DoCells() const override { return static_cast<int>(config_.namespaces.size()); }
  std::string DoCellName(int cell) const override {
    const auto n = static_cast<int>(config_.namespaces.size());
    return "robot " + config_.namespaces[static_cast<std::size_t>(cell % n)];
  }
  const EnvironmentInfo& DoInfo() const override { return info_; }

  DdsRobotConfig config_;
  EnvironmentInfo info_;
};

}  // namespace

bool DdsRobotConfig::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (domain_id < 0 || domain_id > 232) {
    return fail("domain_id must be in [0, 232], got " + std::to_string(domain_id));
  }
  if (namespaces.empty()) return fail("namespaces is empty: give one per robot cell");
  std::set<std::string> seen;
  for (const std::string& ns : namespaces) {
    std::string why;
    if (!dds::IsValidNamespace(ns, &why)) return fail(why);
    // "cell1" and "/cell1" are the same topics.
    if (!seen.insert(dds::TopicName(ns, "")).second) {
      return fail("robot namespace '" + ns + "' is given twice");
    }
  }
  const std::pair<const char*, const std::string*> names[] = {
      {"cmd_twist", &topics.cmd_twist},         {"ee_pose", &topics.ee_pose},
      {"wrench", &topics.wrench},               {"episode_state", &topics.episode_state},
      {"reset_request", &topics.reset_request}, {"reset_reply", &topics.reset_reply},
      {"robot_status", &topics.robot_status},   {"heartbeat", &topics.heartbeat}};
  std::set<std::string> topic_names;
  for (const auto& [field, name] : names) {
    if (!IsTopicName(*name)) {
      return fail(std::string("topics.") + field + " '" + *name + "' is not a ROS 2 name");
    }
    if (!topic_names.insert(*name).second) {
      return fail(std::string("topics.") + field + " '" + *name + "' names another topic too");
    }
  }
  const std::pair<const char*, Seconds> timeouts[] = {{"robot_timeout", robot_timeout},
                                                      {"state_timeout", state_timeout},
                                                      {"reset_timeout", reset_timeout}};
  for (const auto& [field, value] : timeouts) {
    if (!(value.count() > 0.0) || !std::isfinite(value.count()) || value.count() > 1e6) {
      return fail(std::string(field) + " must be in (0, 1e6] s, got " + Exact(value.count()));
    }
  }
  std::string why;
  if (!expected.IsValid(&why)) return fail("expected: " + why);
  if (state_timeout < expected.control_period) {
    return fail("state_timeout " + Exact(state_timeout.count()) +
                " s is below one control period, " + Exact(expected.control_period.count()) +
                " s");
  }
  return true;
}

std::unique_ptr<EnvironmentFactory> MakeDdsEnvironmentFactory(const DdsRobotConfig& config) {
  return std::make_unique<DdsEnvironmentFactory>(config);
}

}  // namespace boptgmm
