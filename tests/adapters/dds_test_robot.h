#pragma once
// A scripted robot for the DDS client's tests: it speaks the robot protocol
// (docs/robots.md) over raw DDS on its own thread, in lock-step, with a
// point-mass finger (p += v · period in the object frame, progress = x), and
// misbehaves on request (NaN, a fault, silence, a refused reset, a status-5
// end, a robot_status of the wrong type). Its episodes are a function of
// the seed, so tests can compare them with numbers.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "dds_entities.h"

namespace boptgmm::testing {

struct TestRobotOptions {
  int domain_id = 0;
  std::string robot_namespace = "robot";
  std::string task = "drawer";
  double control_rate_hz = 30.0;
  std::uint32_t horizon = 40;
  double success_threshold = 0.1;
  std::string progress_unit = "m";
  std::uint32_t protocol_version = 1;
  /// At this step (>= 1), ee_pose.position.x is NaN ...
  int nan_at_step = -1;
  /// ... in this many episodes (the first ones to reach it; -1: all).
  int nan_episodes = -1;
  /// At this step, robot_status reports a fault ("gripper jammed").
  int fault_at_step = -1;
  /// After this step, no state is published (the robot keeps its status).
  int silent_after_step = -1;
  /// At this step, episode_state says status 5 ("controller lost").
  int abort_at_step = -1;
  /// Resets are refused with "e-stop pressed".
  bool refuse_resets = false;
  /// robot_status is published with the Heartbeat type (a wrong driver).
  bool status_of_wrong_type = false;
};

class TestRobot {
 public:
  explicit TestRobot(TestRobotOptions options)
      : options_(std::move(options)),
        participant_(options_.domain_id, dds::LoopbackConfig()),
        status_topic_(participant_,
                      options_.status_of_wrong_type ? boptgmm_msgs_msg_dds__Heartbeat__desc
                                                    : boptgmm_msgs_msg_dds__RobotStatus__desc,
                      Name("robot_status"), dds::StatusQos()),
        pose_topic_(participant_, geometry_msgs_msg_dds__PoseStamped__desc, Name("ee_pose"),
                    dds::StateQos()),
        wrench_topic_(participant_, geometry_msgs_msg_dds__WrenchStamped__desc, Name("wrench"),
                      dds::StateQos()),
        state_topic_(participant_, boptgmm_msgs_msg_dds__EpisodeState__desc,
                     Name("episode_state"), dds::StateQos()),
        reply_topic_(participant_, boptgmm_msgs_msg_dds__ResetReply__desc, Name("reset_reply"),
                     dds::ControlQos()),
        cmd_topic_(participant_, geometry_msgs_msg_dds__TwistStamped__desc, Name("cmd_twist"),
                   dds::CommandQos()),
        request_topic_(participant_, boptgmm_msgs_msg_dds__ResetRequest__desc,
                       Name("reset_request"), dds::ControlQos()),
        status_(participant_, status_topic_, dds::StatusQos()),
        pose_(participant_, pose_topic_, dds::StateQos()),
        wrench_(participant_, wrench_topic_, dds::StateQos()),
        state_(participant_, state_topic_, dds::StateQos()),
        reply_(participant_, reply_topic_, dds::ControlQos()),
        cmd_(participant_, cmd_topic_, dds::CommandQos()),
        request_(participant_, request_topic_, dds::ControlQos()) {
    waitset_ = dds::Entity(dds_create_waitset(participant_.get()));
    stop_ = dds::Entity(dds_create_guardcondition(participant_.get()));
    dds_waitset_attach(waitset_.get(), stop_.get(), 0);
    dds_waitset_attach(waitset_.get(),
                       dds_create_readcondition(cmd_.get(), DDS_ANY_STATE), 1);
    dds_waitset_attach(waitset_.get(),
                       dds_create_readcondition(request_.get(), DDS_ANY_STATE), 2);
    PublishStatus();
    thread_ = std::thread([this] { Serve(); });
  }

  ~TestRobot() {
    dds_set_guardcondition(stop_.get(), true);
    thread_.join();
  }

  TestRobot(const TestRobot&) = delete;
  TestRobot& operator=(const TestRobot&) = delete;

  /// Commands that stepped the finger, over the robot's life.
  int steps_taken() const { return steps_taken_.load(); }
  /// Resets answered.
  int resets() const { return resets_.load(); }
  /// The newest command's linear velocity x (m/s).
  double last_command_x() const { return last_command_x_.load(); }

  /// Where the finger starts for `seed` (object frame, m).
  static void StartOf(std::uint64_t seed, double* x, double* y, double* z) {
    *x = 0.001 * static_cast<double>(seed % 7);
    *y = 0.002 * static_cast<double>(seed % 5);
    *z = 0.05;
  }

 private:
  std::string Name(const char* topic) const {
    return dds::TopicName(options_.robot_namespace, topic);
  }

  std::int64_t PeriodNs() const {
    return static_cast<std::int64_t>(std::llround(1e9 / options_.control_rate_hz));
  }

  void PublishStatus() {
    if (options_.status_of_wrong_type) {
      boptgmm_msgs_msg_dds__Heartbeat_ beat{};
      beat.header.frame_id = const_cast<char*>("");
      beat.controller = const_cast<char*>("not a robot");
      status_.Write(&beat);
      return;
    }
    boptgmm_msgs_msg_dds__RobotStatus_ status{};
    status.header.stamp = dds::ToStamp(clock_ns_);
    status.header.frame_id = const_cast<char*>("");
    status.protocol_version = options_.protocol_version;
    status.state = faulted_ ? 3 : (in_episode_ ? 2 : 0);
    status.fault = const_cast<char*>(faulted_ ? "gripper jammed" : "");
    status.task = const_cast<char*>(options_.task.c_str());
    status.control_rate_hz = options_.control_rate_hz;
    status.horizon = options_.horizon;
    status.success_threshold = options_.success_threshold;
    status.progress_unit = const_cast<char*>(options_.progress_unit.c_str());
    status.mode = 1;
    status_.Write(&status);
  }

  void PublishState(std::uint8_t status) {
    if (options_.silent_after_step >= 0 && step_ > options_.silent_after_step) return;
    const auto stamp = dds::ToStamp(clock_ns_);
    geometry_msgs_msg_dds__PoseStamped_ pose{};
    pose.header.stamp = stamp;
    pose.header.frame_id = const_cast<char*>("object");
    const bool nan = step_ == options_.nan_at_step &&
                     (options_.nan_episodes < 0 || nans_sent_ < options_.nan_episodes);
    if (nan) ++nans_sent_;
    pose.pose.position.x = nan ? std::numeric_limits<double>::quiet_NaN() : x_;
    pose.pose.position.y = y_;
    pose.pose.position.z = z_;
    pose.pose.orientation.w = 1.0;
    geometry_msgs_msg_dds__WrenchStamped_ wrench{};
    wrench.header.stamp = stamp;
    wrench.header.frame_id = const_cast<char*>("world");
    wrench.wrench.force.z = -0.5 * static_cast<double>(step_);
    boptgmm_msgs_msg_dds__EpisodeState_ state{};
    state.header.stamp = stamp;
    state.header.frame_id = const_cast<char*>("object");
    state.episode_seed = seed_;
    state.step = static_cast<std::uint32_t>(step_);
    state.progress = x_;
    state.progress_velocity = vx_;
    state.auxiliary = 0.0;
    state.ee_position_world.x = x_ + 1.0;
    state.ee_position_world.y = y_;
    state.ee_position_world.z = z_;
    state.status = status;
    state.message = const_cast<char*>(status == 5 ? "controller lost" : "");
    pose_.Write(&pose);
    wrench_.Write(&wrench);
    state_.Write(&state);
  }

  void OnRequest(const boptgmm_msgs_msg_dds__ResetRequest_& request) {
    // As the simbot does: a request id seen last is a repeated request,
    // answered with the same reply and no second reset.
    if (replied_ && request.request_id == last_reply_.request_id) {
      reply_.Write(&last_reply_);
      return;
    }
    boptgmm_msgs_msg_dds__ResetReply_ reply{};
    reply.request_id = request.request_id;
    const bool accept = !options_.refuse_resets && !faulted_;
    reply.accepted = accept;
    reply.message = const_cast<char*>(accept ? "" : "e-stop pressed");
    clock_ns_ += PeriodNs();
    reply.first_stamp = dds::ToStamp(clock_ns_);
    if (accept) {
      seed_ = request.episode_seed;
      StartOf(seed_, &x_, &y_, &z_);
      reply.start_position_object.x = x_;
      reply.start_position_object.y = y_;
      reply.start_position_object.z = z_;
      vx_ = 0.0;
      step_ = 0;
      in_episode_ = true;
    }
    reply_.Write(&reply);
    last_reply_ = reply;
    last_reply_.message = const_cast<char*>("");
    replied_ = true;
    ++resets_;
    if (accept) PublishState(0);
    PublishStatus();
  }

  void OnCommand(const geometry_msgs_msg_dds__TwistStamped_& command) {
    last_command_x_ = command.twist.linear.x;
    if (!in_episode_ || dds::ToNanoseconds(command.header.stamp) != clock_ns_) return;
    const double period = 1.0 / options_.control_rate_hz;
    vx_ = command.twist.linear.x;
    x_ += command.twist.linear.x * period;
    y_ += command.twist.linear.y * period;
    z_ += command.twist.linear.z * period;
    ++step_;
    ++steps_taken_;
    clock_ns_ += PeriodNs();
    std::uint8_t status = 0;
    if (step_ == options_.fault_at_step) {
      faulted_ = true;
      PublishStatus();
    }
    if (step_ == options_.abort_at_step) {
      status = 5;
    } else if (x_ >= options_.success_threshold) {
      status = 1;
    } else if (step_ >= static_cast<int>(options_.horizon)) {
      status = 2;
    }
    if (status != 0) in_episode_ = false;
    PublishState(status);
  }

  void Serve() {
    dds::OwnedSample<geometry_msgs_msg_dds__TwistStamped_> command(
        geometry_msgs_msg_dds__TwistStamped__desc);
    dds::OwnedSample<boptgmm_msgs_msg_dds__ResetRequest_> request(
        boptgmm_msgs_msg_dds__ResetRequest__desc);
    for (;;) {
      dds_attach_t woke[3];
      const dds_return_t n = dds_waitset_wait(waitset_.get(), woke, 3, DDS_MSECS(250));
      for (dds_return_t i = 0; i < n; ++i) {
        if (woke[i] == 0) return;
      }
      while (request_.Take(&request.value()) == 1) OnRequest(request.value());
      while (cmd_.Take(&command.value()) == 1) OnCommand(command.value());
      if (n == 0) PublishStatus();  // 4 Hz when idle
    }
  }

  TestRobotOptions options_;
  dds::Participant participant_;
  dds::Topic status_topic_;
  dds::Topic pose_topic_;
  dds::Topic wrench_topic_;
  dds::Topic state_topic_;
  dds::Topic reply_topic_;
  dds::Topic cmd_topic_;
  dds::Topic request_topic_;
  dds::Writer status_;
  dds::Writer pose_;
  dds::Writer wrench_;
  dds::Writer state_;
  dds::Writer reply_;
  dds::Reader cmd_;
  dds::Reader request_;
  dds::Entity waitset_;
  dds::Entity stop_;
  std::thread thread_;

  // The robot's state, touched only by its thread after construction.
  std::int64_t clock_ns_ = 1'000'000'000;
  std::uint64_t seed_ = 0;
  int step_ = 0;
  double x_ = 0.0, y_ = 0.0, z_ = 0.0, vx_ = 0.0;
  bool in_episode_ = false;
  bool faulted_ = false;
  int nans_sent_ = 0;
  bool replied_ = false;
  boptgmm_msgs_msg_dds__ResetReply_ last_reply_{};
  std::atomic<int> steps_taken_{0};
  std::atomic<int> resets_{0};
  std::atomic<double> last_command_x_{0.0};
};

}  // namespace boptgmm::testing
