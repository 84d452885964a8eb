// The DDS robot protocol's entity layer and the robot-side server, against a
// raw-DDS peer in this process (its own domain id per test case, Cyclone on
// loopback only): resets, lock-step stepping bit for bit equal to the
// in-process environment, refused resets, fault status, the real-time
// watchdog and stamps that never go back.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>
#include <cmath>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <catch2/catch.hpp>

#include "boptgmm/adapters/dds/dds_robot_server.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/domain/errors.h"
#include "adapters/flag_stop.h"
#include "dds_entities.h"

namespace boptgmm {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kTimeout = std::chrono::seconds(30);

std::unique_ptr<EnvironmentFactory> FactoryFor(const std::string& task) {
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters(task);
  return MakeMujocoEnvironmentFactory(config);
}

using testing::FlagStop;

// ServeEnvironmentOverDds on its own thread with a fresh environment of
// `task`; stops and joins on destruction.
class ServerThread {
 public:
  ServerThread(DdsRobotServerConfig config, const std::string& task)
      : config_(std::move(config)), factory_(FactoryFor(task)), environment_(factory_->Create()) {
    thread_ = std::thread([this] {
      try {
        summary_ = ServeEnvironmentOverDds(config_, *environment_, stop_, [this] { ready_ = true; });
      } catch (...) {
        error_ = std::current_exception();
        ready_ = true;
      }
    });
    const auto deadline = Clock::now() + kTimeout;
    while (!ready_ && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (error_) std::rethrow_exception(error_);
    REQUIRE(ready_);
  }
  ~ServerThread() { Stop(); }

  DdsRobotServerSummary Stop() {
    if (thread_.joinable()) {
      stop_.Request();
      thread_.join();
    }
    return summary_;
  }

 private:
  DdsRobotServerConfig config_;
  std::unique_ptr<EnvironmentFactory> factory_;
  std::unique_ptr<Environment> environment_;
  FlagStop stop_;
  std::atomic<bool> ready_{false};
  std::exception_ptr error_;
  DdsRobotServerSummary summary_;
  std::thread thread_;
};

DdsRobotServerConfig ServerConfig(int domain, const std::string& robot_namespace,
                                  DdsRobotMode mode) {
  DdsRobotServerConfig config;
  config.domain_id = domain;
  config.robot_namespace = robot_namespace;
  config.mode = mode;
  config.dds_config = dds::LoopbackConfig();
  return config;
}

// One state sample as the three state topics carried it.
struct Sample {
  std::int64_t stamp_ns = 0;
  std::uint64_t seed = 0;
  std::uint32_t step = 0;
  Observation observation;
  std::uint8_t status = 0;
  std::string message;
  std::string pose_frame, wrench_frame;
};

struct Reply {
  std::uint64_t request_id = 0;
  bool accepted = false;
  std::string message;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  std::int64_t first_stamp_ns = 0;
};

struct Status {
  std::uint32_t protocol_version = 0;
  std::uint8_t state = 255;
  std::string fault, task, progress_unit;
  double control_rate_hz = 0.0, success_threshold = 0.0;
  std::uint32_t horizon = 0;
  std::uint8_t mode = 255;
};

// The optimiser's end of the protocol, raw: what a client written from
// docs/robots.md would do, with the entity layer and generated types.
class Peer {
 public:
  Peer(int domain, const std::string& robot_namespace)
      : participant_(domain, dds::LoopbackConfig()),
        topics_(participant_, robot_namespace),
        cmd_writer_(participant_, topics_.cmd_twist),
        request_writer_(participant_, topics_.reset_request),
        fault_writer_(participant_, topics_.fault_injection),
        pose_reader_(participant_, topics_.ee_pose),
        wrench_reader_(participant_, topics_.wrench),
        state_reader_(participant_, topics_.episode_state),
        reply_reader_(participant_, topics_.reset_reply),
        status_reader_(participant_, topics_.robot_status) {
    // A volatile sample written before the robot's reader matched is lost:
    // wait for the robot to be there.
    for (const dds::Writer* writer : {&cmd_writer_, &request_writer_, &fault_writer_}) {
      const auto deadline = Clock::now() + kTimeout;
      while (dds::MatchedReaders(*writer) == 0 && Clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      REQUIRE(dds::MatchedReaders(*writer) == 1);
    }
  }

  // Writes the request until its reply arrives (the robot answers a
  // repeated request id with the same reply and does not reset twice).
  Reply Reset(std::uint64_t request_id, std::uint64_t seed, const std::string& task) {
    boptgmm_msgs_msg_dds__ResetRequest_ request{};
    request.request_id = request_id;
    request.episode_seed = seed;
    request.task = const_cast<char*>(task.c_str());
    dds::OwnedSample<boptgmm_msgs_msg_dds__ResetReply_> got(boptgmm_msgs_msg_dds__ResetReply__desc);
    const auto deadline = Clock::now() + kTimeout;
    auto next_write = Clock::now();
    while (Clock::now() < deadline) {
      if (Clock::now() >= next_write) {
        REQUIRE(request_writer_.Write(&request) == DDS_RETCODE_OK);
        next_write = Clock::now() + std::chrono::milliseconds(200);
      }
      while (reply_reader_.Take(&got.value()) == 1) {
        const auto& r = got.value();
        if (r.request_id != request_id) continue;
        Reply reply;
        reply.request_id = r.request_id;
        reply.accepted = r.accepted;
        reply.message = r.message;
        reply.start = {r.start_position_object.x, r.start_position_object.y, r.start_position_object.z};
        reply.first_stamp_ns = dds::ToNanoseconds(r.first_stamp);
        return reply;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    FAIL("no reset reply within the timeout");
    return {};
  }

  // The next complete sample (three topics, equal stamps) whose stamp is
  // newer than `after_ns`.
  Sample Next(std::int64_t after_ns) {
    const auto deadline = Clock::now() + kTimeout;
    while (Clock::now() < deadline) {
      Poll();
      if (pose_.stamp_ns > after_ns && pose_.stamp_ns == wrench_stamp_ &&
          pose_.stamp_ns == state_stamp_) {
        return pose_;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    FAIL("no state sample newer than " << after_ns << " within the timeout");
    return {};
  }

  void Command(std::int64_t stamp_ns, const Eigen::Vector3d& v) {
    geometry_msgs_msg_dds__TwistStamped_ command{};
    command.header.stamp = dds::ToStamp(stamp_ns);
    command.header.frame_id = const_cast<char*>("object");
    command.twist.linear = {v.x(), v.y(), v.z()};
    REQUIRE(cmd_writer_.Write(&command) == DDS_RETCODE_OK);
  }

  void Inject(RobotFaultKind kind, std::uint32_t duration_ms, std::uint32_t after_steps,
              const std::string& message) {
    boptgmm_msgs_msg_dds__FaultInjection_ fault{};
    fault.kind = static_cast<std::uint8_t>(kind);
    fault.duration_ms = duration_ms;
    fault.after_steps = after_steps;
    fault.message = const_cast<char*>(message.c_str());
    REQUIRE(fault_writer_.Write(&fault) == DDS_RETCODE_OK);
  }

  // Waits until a robot_status sample satisfies `accept`.
  template <typename Predicate>
  Status WaitStatus(Predicate accept) {
    dds::OwnedSample<boptgmm_msgs_msg_dds__RobotStatus_> got(boptgmm_msgs_msg_dds__RobotStatus__desc);
    const auto deadline = Clock::now() + kTimeout;
    while (Clock::now() < deadline) {
      while (status_reader_.Take(&got.value()) == 1) {
        const auto& s = got.value();
        Status status{s.protocol_version, s.state, s.fault, s.task, s.progress_unit,
                      s.control_rate_hz, s.success_threshold, s.horizon, s.mode};
        if (accept(status)) return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    FAIL("no robot_status sample as expected within the timeout");
    return {};
  }

  void StartHeartbeat() {
    heartbeat_writer_ = std::make_unique<dds::Writer>(participant_, topics_.heartbeat);
    boptgmm_msgs_msg_dds__Heartbeat_ beat{};
    beat.controller = const_cast<char*>("test peer");
    REQUIRE(heartbeat_writer_->Write(&beat) == DDS_RETCODE_OK);
  }
  void StopHeartbeat() { heartbeat_writer_.reset(); }

 private:
  void Poll() {
    dds::OwnedSample<geometry_msgs_msg_dds__PoseStamped_> pose(geometry_msgs_msg_dds__PoseStamped__desc);
    while (pose_reader_.Take(&pose.value()) == 1) {
      const auto& p = pose.value();
      pose_.stamp_ns = dds::ToNanoseconds(p.header.stamp);
      pose_.pose_frame = p.header.frame_id;
      pose_.observation.p_object_ee = {p.pose.position.x, p.pose.position.y, p.pose.position.z};
    }
    dds::OwnedSample<geometry_msgs_msg_dds__WrenchStamped_> wrench(geometry_msgs_msg_dds__WrenchStamped__desc);
    while (wrench_reader_.Take(&wrench.value()) == 1) {
      const auto& w = wrench.value();
      wrench_stamp_ = dds::ToNanoseconds(w.header.stamp);
      pose_.wrench_frame = w.header.frame_id;
      pose_.observation.f_world_wrist = {w.wrench.force.x, w.wrench.force.y, w.wrench.force.z};
      pose_.observation.tau_world_wrist = {w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z};
    }
    dds::OwnedSample<boptgmm_msgs_msg_dds__EpisodeState_> state(boptgmm_msgs_msg_dds__EpisodeState__desc);
    while (state_reader_.Take(&state.value()) == 1) {
      const auto& e = state.value();
      state_stamp_ = dds::ToNanoseconds(e.header.stamp);
      pose_.seed = e.episode_seed;
      pose_.step = e.step;
      pose_.observation.object_joint = e.progress;
      pose_.observation.object_joint_velocity = e.progress_velocity;
      pose_.observation.auxiliary_joint = e.auxiliary;
      pose_.observation.p_world_ee = {e.ee_position_world.x, e.ee_position_world.y, e.ee_position_world.z};
      pose_.observation.time = std::chrono::duration<double>(e.step / 30.0);
      pose_.status = e.status;
      pose_.message = e.message;
    }
  }

  dds::Participant participant_;
  dds::ProtocolTopics topics_;
  dds::Writer cmd_writer_, request_writer_, fault_writer_;
  dds::Reader pose_reader_, wrench_reader_, state_reader_, reply_reader_, status_reader_;
  std::unique_ptr<dds::Writer> heartbeat_writer_;
  Sample pose_;  // the newest of each topic, merged
  std::int64_t wrench_stamp_ = -1, state_stamp_ = -1;
};

// bopt-gmm-simbot as a child process with its stdout in a file.
class SimbotProcess {
 public:
  explicit SimbotProcess(std::vector<std::string> args)
      : out_(std::filesystem::temp_directory_path() /
             ("simbot_" + std::to_string(::getpid()) + "_" + args[1] + ".out")) {
    const std::string binary = std::string(BOPTGMM_BINARY_DIR) + "/bin/bopt-gmm-simbot";
    args.insert(args.begin(), binary);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string out = out_.string();
    pid_ = ::fork();
    REQUIRE(pid_ >= 0);
    if (pid_ == 0) {
      const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) ::dup2(fd, 1);
      ::execv(binary.c_str(), argv.data());
      ::_exit(127);
    }
  }
  ~SimbotProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    std::error_code ignored;
    std::filesystem::remove(out_, ignored);
  }

  // What it printed so far.
  std::string Output() const {
    std::ifstream in(out_);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }

  void WaitForOutput(const std::string& text) const {
    const auto deadline = Clock::now() + kTimeout;
    while (Output().find(text) == std::string::npos && Clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    REQUIRE(Output().find(text) != std::string::npos);
  }

  void Signal(int signal) const { ::kill(pid_, signal); }

  // The exit code, or -(signal) when it was killed; fails after the timeout.
  int Wait() {
    const auto deadline = Clock::now() + kTimeout;
    int status = 0;
    while (Clock::now() < deadline) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL("bopt-gmm-simbot did not exit within the timeout");
    return -1;
  }

 private:
  std::filesystem::path out_;
  pid_t pid_ = 0;
};

// Bitwise equality of two doubles (NaN payloads too), so a test fails on
// the last bit.
bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool SameBits(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return SameBits(a.x(), b.x()) && SameBits(a.y(), b.y()) && SameBits(a.z(), b.z());
}

void CheckSameObservation(const Observation& dds, const Observation& in_process) {
  CHECK(SameBits(dds.p_object_ee, in_process.p_object_ee));
  CHECK(SameBits(dds.p_world_ee, in_process.p_world_ee));
  CHECK(SameBits(dds.f_world_wrist, in_process.f_world_wrist));
  CHECK(SameBits(dds.tau_world_wrist, in_process.tau_world_wrist));
  CHECK(SameBits(dds.object_joint, in_process.object_joint));
  CHECK(SameBits(dds.object_joint_velocity, in_process.object_joint_velocity));
  CHECK(SameBits(dds.auxiliary_joint, in_process.auxiliary_joint));
}

std::uint8_t Code(EpisodeStatus status) {
  switch (status) {
    case EpisodeStatus::kRunning: return 0;
    case EpisodeStatus::kSuccess: return 1;
    case EpisodeStatus::kHorizon: return 2;
    case EpisodeStatus::kLeftWorkspace: return 3;
    case EpisodeStatus::kSimulationError: return 4;
    case EpisodeStatus::kAborted: return 5;
  }
  return 255;
}

TEST_CASE("robot namespaces follow the ROS 2 rules and map to rt/ topic names",
          "[adapters][dds]") {
  std::string error;
  CHECK(dds::IsValidNamespace("cell1", &error));
  CHECK(dds::IsValidNamespace("/lab/cell_2", &error));
  CHECK(dds::IsValidNamespace("", &error));
  CHECK(dds::TopicName("cell1", "ee_pose") == "rt/cell1/ee_pose");
  CHECK(dds::TopicName("/lab/cell_2", "cmd_twist") == "rt/lab/cell_2/cmd_twist");
  CHECK(dds::TopicName("", "heartbeat") == "rt/heartbeat");
  CHECK_FALSE(dds::IsValidNamespace("cell-1", &error));
  CHECK(error == "invalid robot namespace 'cell-1': '-' is not allowed (letters, digits, '_' and '/' only)");
  CHECK_FALSE(dds::IsValidNamespace("1cell", &error));
  CHECK(error.find("must start with a letter or '_', not '1'") != std::string::npos);
  CHECK_FALSE(dds::IsValidNamespace("a//b", &error));
  CHECK_FALSE(dds::IsValidNamespace("a/", &error));
  CHECK_THROWS_AS(dds::TopicName("a b", "ee_pose"), InvalidArgument);
}

struct QosFacts {
  dds_reliability_kind_t reliability;
  std::int32_t depth;
  dds_durability_kind_t durability;
  bool liveliness;  // automatic with a 1 s lease
};

void CheckQos(const dds::Qos& qos, const QosFacts& expected) {
  dds_reliability_kind_t reliability{};
  dds_duration_t blocking = 0;
  REQUIRE(dds_qget_reliability(qos.get(), &reliability, &blocking));
  CHECK(reliability == expected.reliability);
  dds_history_kind_t history{};
  std::int32_t depth = 0;
  REQUIRE(dds_qget_history(qos.get(), &history, &depth));
  CHECK(history == DDS_HISTORY_KEEP_LAST);
  CHECK(depth == expected.depth);
  dds_durability_kind_t durability{};
  REQUIRE(dds_qget_durability(qos.get(), &durability));
  CHECK(durability == expected.durability);
  dds_liveliness_kind_t liveliness{};
  dds_duration_t lease = 0;
  const bool has_liveliness = dds_qget_liveliness(qos.get(), &liveliness, &lease);
  CHECK(has_liveliness == expected.liveliness);
  if (expected.liveliness) {
    CHECK(liveliness == DDS_LIVELINESS_AUTOMATIC);
    CHECK(lease == DDS_SECS(1));
  }
  std::uint32_t n = 0;
  dds_data_representation_id_t* ids = nullptr;
  REQUIRE(dds_qget_data_representation(qos.get(), &n, &ids));
  REQUIRE(n == 1u);
  CHECK(ids[0] == DDS_DATA_REPRESENTATION_XCDR1);
  dds_free(ids);
}

TEST_CASE("the protocol's topics have their names, types and QoS profiles", "[adapters][dds]") {
  CheckQos(dds::StateQos(), {DDS_RELIABILITY_BEST_EFFORT, 1, DDS_DURABILITY_VOLATILE, false});
  CheckQos(dds::CommandQos(), {DDS_RELIABILITY_RELIABLE, 1, DDS_DURABILITY_VOLATILE, false});
  CheckQos(dds::ControlQos(), {DDS_RELIABILITY_RELIABLE, 8, DDS_DURABILITY_VOLATILE, false});
  CheckQos(dds::StatusQos(), {DDS_RELIABILITY_RELIABLE, 1, DDS_DURABILITY_TRANSIENT_LOCAL, true});
  CheckQos(dds::HeartbeatQos(), {DDS_RELIABILITY_BEST_EFFORT, 1, DDS_DURABILITY_VOLATILE, true});

  dds::Participant participant(49, dds::LoopbackConfig());
  const dds::ProtocolTopics topics(participant, "/lab/cell1");
  const auto check = [](const dds::Topic& topic, const char* name, const char* type,
                        dds::Qos (*profile)()) {
    CHECK(topic.name() == std::string("rt/lab/cell1/") + name);
    CHECK(std::string(topic.descriptor().m_typename) == type);
    CHECK(topic.profile() == profile);
  };
  check(topics.cmd_twist, "cmd_twist", "geometry_msgs::msg::dds_::TwistStamped_", dds::CommandQos);
  check(topics.ee_pose, "ee_pose", "geometry_msgs::msg::dds_::PoseStamped_", dds::StateQos);
  check(topics.wrench, "wrench", "geometry_msgs::msg::dds_::WrenchStamped_", dds::StateQos);
  check(topics.episode_state, "episode_state", "boptgmm_msgs::msg::dds_::EpisodeState_", dds::StateQos);
  check(topics.reset_request, "reset_request", "boptgmm_msgs::msg::dds_::ResetRequest_", dds::ControlQos);
  check(topics.reset_reply, "reset_reply", "boptgmm_msgs::msg::dds_::ResetReply_", dds::ControlQos);
  check(topics.robot_status, "robot_status", "boptgmm_msgs::msg::dds_::RobotStatus_", dds::StatusQos);
  check(topics.heartbeat, "heartbeat", "boptgmm_msgs::msg::dds_::Heartbeat_", dds::HeartbeatQos);
  check(topics.fault_injection, "fault_injection", "boptgmm_msgs::msg::dds_::FaultInjection_",
        dds::ControlQos);
  const dds::Topic bare(participant, boptgmm_msgs_msg_dds__Heartbeat__desc, "rt/bare", dds::HeartbeatQos());
  CHECK_THROWS_WITH(dds::Writer(participant, bare), Catch::Contains("without a QoS profile"));
}

TEST_CASE("stamps convert to nanoseconds and back", "[adapters][dds]") {
  const std::int64_t t = 1'766'000'000'123'456'789;
  const builtin_interfaces_msg_dds__Time_ stamp = dds::ToStamp(t);
  CHECK(stamp.sec == 1'766'000'000);
  CHECK(stamp.nanosec == 123'456'789u);
  CHECK(dds::ToNanoseconds(stamp) == t);
  CHECK(dds::ToStamp(-1).sec == -1);
  CHECK(dds::ToStamp(-1).nanosec == 999'999'999u);
}

TEST_CASE("a participant on a loopback domain writes and takes a sample, and its errors name the topic",
          "[adapters][dds]") {
  dds::Participant writer_side(40, dds::LoopbackConfig());
  dds::Participant reader_side(40, dds::LoopbackConfig());
  const std::string name = dds::TopicName("entities", "reset_request");
  dds::Topic topic_w(writer_side, boptgmm_msgs_msg_dds__ResetRequest__desc, name, dds::ControlQos());
  dds::Topic topic_r(reader_side, boptgmm_msgs_msg_dds__ResetRequest__desc, name, dds::ControlQos());
  dds::Reader reader(reader_side, topic_r, dds::ControlQos());
  dds::Writer writer(writer_side, topic_w, dds::ControlQos());

  boptgmm_msgs_msg_dds__ResetRequest_ request{};
  request.request_id = 7;
  request.episode_seed = 12345678901234ull;
  request.task = const_cast<char*>("drawer");
  dds::OwnedSample<boptgmm_msgs_msg_dds__ResetRequest_> got(boptgmm_msgs_msg_dds__ResetRequest__desc);
  int taken = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (taken == 0 && Clock::now() < deadline) {
    REQUIRE(writer.Write(&request) == DDS_RETCODE_OK);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    taken = reader.Take(&got.value());
  }
  REQUIRE(taken == 1);
  CHECK(got.value().request_id == 7u);
  CHECK(got.value().episode_seed == 12345678901234ull);
  CHECK(std::string(got.value().task) == "drawer");

  // The same name with another type in the same participant is refused.
  try {
    dds::Topic clash(writer_side, geometry_msgs_msg_dds__PoseStamped__desc, name, dds::StateQos());
    FAIL("a topic name with two types was accepted");
  } catch (const DdsError& e) {
    const std::string message = e.what();
    CHECK(message.find("'rt/entities/reset_request'") != std::string::npos);
    CHECK(message.find("geometry_msgs::msg::dds_::PoseStamped_") != std::string::npos);
    CHECK(message.find("domain 40") != std::string::npos);
  }
  // Another configuration of a domain this process already uses is refused.
  CHECK_THROWS_WITH(dds::Participant(40, "<CycloneDDS/>"),
                    Catch::Contains("already uses it"));
  CHECK_THROWS_AS(dds::Participant(233, ""), InvalidArgument);
  // A configuration file given as a URI, as --dds-config takes it.
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("loopback_" + std::to_string(::getpid()) + ".xml");
  std::ofstream(file) << dds::LoopbackConfig();
  CHECK_NOTHROW(dds::Participant(52, "file://" + file.string()));
  std::filesystem::remove(file);
  CHECK_THROWS_WITH(dds::Participant(53, "file:///nonexistent/cyclone.xml"),
                    Catch::Contains("cannot create the DDS domain") &&
                        Catch::Contains("its reason is the line it logged just above"));
  CHECK_THROWS_WITH(dds::Participant(41, "<CycloneDDS><Domain><Nonsense/></Domain></CycloneDDS>"),
                    Catch::Contains("cannot create the DDS domain"));
}

TEST_CASE("a lock-step robot server steps bit for bit as the in-process environment, "
          "and its stamps never go back across episodes",
          "[adapters][dds]") {
  ServerThread server(ServerConfig(42, "lab/cell1", DdsRobotMode::kLockStep), "drawer");
  Peer peer(42, "lab/cell1");
  const Status status = peer.WaitStatus([](const Status& s) { return s.state == 0; });
  CHECK(status.protocol_version == 1u);
  CHECK(status.task == "drawer");
  CHECK(status.mode == 1);
  CHECK(status.horizon == 600u);
  CHECK(status.control_rate_hz == 30.0);
  CHECK(status.progress_unit == "m");

  const auto reference_factory = FactoryFor("drawer");
  const auto reference = reference_factory->Create();
  const std::unique_ptr<EpisodeController> demonstrator =
      MakeScriptedDemonstrator(DefaultTaskParameters("drawer"));
  const std::int64_t period_ns = 33'333'333;  // round(1e9 / 30)
  std::int64_t last_stamp = 0;
  std::uint64_t total_steps = 0;
  for (const std::uint64_t seed : {11ull, 12ull}) {
    const Reply reply = peer.Reset(seed, seed, "drawer");
    REQUIRE(reply.accepted);
    CHECK(reply.message.empty());
    CHECK(reply.first_stamp_ns > last_stamp);  // never back, across episodes too
    const Observation first = reference->Reset(seed);
    CHECK(SameBits(reply.start, first.p_object_ee));
    Sample sample = peer.Next(last_stamp);
    CHECK(sample.stamp_ns == reply.first_stamp_ns);
    CHECK(sample.step == 0u);
    CHECK(sample.seed == seed);
    CHECK(sample.pose_frame == "object");
    CHECK(sample.wrench_frame == "world");
    CheckSameObservation(sample.observation, first);
    demonstrator->Begin(seed, sample.observation);
    StepResult expected{first, EpisodeStatus::kRunning};
    while (sample.status == 0) {
      const Eigen::Vector3d v = demonstrator->Command(sample.observation);
      expected = reference->Step(v);
      peer.Command(sample.stamp_ns, v);
      // In the second episode every command is sent twice, as a client that
      // repeats an unanswered command would: the robot steps once.
      if (seed == 12) peer.Command(sample.stamp_ns, v);
      const Sample next = peer.Next(sample.stamp_ns);
      REQUIRE(next.step == sample.step + 1);
      CHECK(next.stamp_ns == reply.first_stamp_ns + next.step * period_ns);
      CheckSameObservation(next.observation, expected.observation);
      REQUIRE(next.status == Code(expected.status));
      sample = next;
      ++total_steps;
    }
    CHECK(sample.status == 1);  // the demonstrator opens the drawer
    last_stamp = sample.stamp_ns;
  }
  // A reset in the middle of an episode starts later than its last sample.
  const Reply third = peer.Reset(3, 13, "drawer");
  REQUIRE(third.accepted);
  Sample sample = peer.Next(last_stamp);
  peer.Command(sample.stamp_ns, Eigen::Vector3d(0.0, 0.0, 0.01));
  sample = peer.Next(sample.stamp_ns);
  peer.Command(sample.stamp_ns - 1, Eigen::Vector3d(0.0, 0.0, 0.01));  // not the newest stamp: ignored
  const Reply fourth = peer.Reset(4, 14, "drawer");
  REQUIRE(fourth.accepted);
  CHECK(fourth.first_stamp_ns > sample.stamp_ns);
  CHECK(peer.Next(sample.stamp_ns).step == 0u);
  const DdsRobotServerSummary summary = server.Stop();
  CHECK(summary.resets_accepted == 4u);
  CHECK(summary.steps == total_steps + 1);
  CHECK(summary.commands_ignored >= 1u);  // repeats taken after their step, and the stale one
  CHECK(summary.wakeups < 10 * summary.steps + 100);
}

TEST_CASE("door and hatch episodes step bit for bit too, and a non-finite command ends one with "
          "status 4 and the environment's message",
          "[adapters][dds]") {
  for (const std::string task : {"door", "hatch"}) {
    ServerThread server(ServerConfig(54, task, DdsRobotMode::kLockStep), task);
    Peer peer(54, task);
    const auto reference_factory = FactoryFor(task);
    const auto reference = reference_factory->Create();
    const std::unique_ptr<EpisodeController> demonstrator =
        MakeScriptedDemonstrator(DefaultTaskParameters(task));
    REQUIRE(peer.Reset(1, 61, task).accepted);
    Observation expected = reference->Reset(61);
    Sample sample = peer.Next(0);
    CheckSameObservation(sample.observation, expected);
    demonstrator->Begin(61, sample.observation);
    double largest_auxiliary = 0.0;
    // The hatch episode gets a NaN command at step 40.
    while (sample.status == 0) {
      Eigen::Vector3d v = demonstrator->Command(sample.observation);
      if (task == "hatch" && sample.step == 40) v.x() = std::nan("");
      const StepResult result = reference->Step(v);
      peer.Command(sample.stamp_ns, v);
      sample = peer.Next(sample.stamp_ns);
      CheckSameObservation(sample.observation, result.observation);
      REQUIRE(sample.status == Code(result.status));
      largest_auxiliary = std::max(largest_auxiliary, std::abs(sample.observation.auxiliary_joint));
    }
    if (task == "door") {
      CHECK(sample.status == 1);
      CHECK(largest_auxiliary > 0.1);  // the handle turned: the auxiliary joint travels
      CHECK(sample.message.empty());
    } else {
      CHECK(sample.status == 4);
      CHECK(sample.step == 41u);
      CHECK(sample.message == reference->FailureMessage());
      CHECK_FALSE(sample.message.empty());
    }
  }
}

TEST_CASE("a reset for another task is refused with the reason", "[adapters][dds]") {
  ServerThread server(ServerConfig(43, "cell", DdsRobotMode::kLockStep), "hatch");
  Peer peer(43, "cell");
  const Reply reply = peer.Reset(1, 5, "drawer");
  CHECK_FALSE(reply.accepted);
  CHECK(reply.message == "this robot serves task 'hatch', not 'drawer'");
  CHECK(peer.Reset(2, 5, "hatch").accepted);
  const DdsRobotServerSummary summary = server.Stop();
  CHECK(summary.resets_refused == 1u);
  CHECK(summary.resets_accepted == 1u);
}

TEST_CASE("an injected fault status shows in robot_status, aborts the episode and refuses resets "
          "until cleared",
          "[adapters][dds]") {
  ServerThread server(ServerConfig(44, "cell", DdsRobotMode::kLockStep), "hatch");
  Peer peer(44, "cell");
  REQUIRE(peer.Reset(1, 5, "hatch").accepted);
  Sample sample = peer.Next(0);
  peer.Command(sample.stamp_ns, Eigen::Vector3d(0.01, 0.0, 0.0));
  sample = peer.Next(sample.stamp_ns);
  peer.Inject(RobotFaultKind::kFaultStatus, 0, 0, "e-stop pressed");
  const Status faulted = peer.WaitStatus([](const Status& s) { return s.state == 3; });
  CHECK(faulted.fault == "e-stop pressed");
  const Sample aborted = peer.Next(sample.stamp_ns);
  CHECK(aborted.status == 5);
  CHECK(aborted.message == "robot fault: e-stop pressed");
  CHECK(aborted.step == sample.step);  // no step: the robot holds still
  const Reply refused = peer.Reset(2, 6, "hatch");
  CHECK_FALSE(refused.accepted);
  CHECK(refused.message == "robot fault: e-stop pressed");
  peer.Inject(RobotFaultKind::kClear, 0, 0, "");
  const Status cleared = peer.WaitStatus([](const Status& s) { return s.state == 0; });
  CHECK(cleared.fault.empty());
  CHECK(peer.Reset(3, 6, "hatch").accepted);
}

TEST_CASE("a robot whose controller's heartbeat is lost ends the episode with status 5",
          "[adapters][dds]") {
  ServerThread server(ServerConfig(46, "cell", DdsRobotMode::kLockStep), "hatch");
  Peer peer(46, "cell");
  peer.StartHeartbeat();
  REQUIRE(peer.Reset(1, 5, "hatch").accepted);
  Sample sample = peer.Next(0);
  peer.Command(sample.stamp_ns, Eigen::Vector3d(0.01, 0.0, 0.0));
  sample = peer.Next(sample.stamp_ns);
  peer.StopHeartbeat();
  const Sample lost = peer.Next(sample.stamp_ns);
  CHECK(lost.status == 5);
  CHECK(lost.message == "controller lost: its heartbeat's liveliness expired");
  CHECK(lost.step == 1u);
}

TEST_CASE("a real-time robot stops the end effector when commands stop (its watchdog)",
          "[adapters][dds]") {
  DdsRobotServerConfig config = ServerConfig(45, "cell", DdsRobotMode::kRealTime);
  config.time_scale = 4.0;  // 120 steps per wall second
  config.watchdog = std::chrono::duration<double>(0.2);
  ServerThread server(config, "drawer");
  Peer peer(45, "cell");
  const Status status = peer.WaitStatus([](const Status&) { return true; });
  CHECK(status.mode == 0);
  const Reply reply = peer.Reset(1, 21, "drawer");
  REQUIRE(reply.accepted);
  const Sample first = peer.Next(0);
  // Command -x (towards the robot: free space) for half a wall second.
  const Eigen::Vector3d v(-0.03, 0.0, 0.0);
  Sample sample = first;
  const auto until = Clock::now() + std::chrono::milliseconds(500);
  while (Clock::now() < until) {
    sample = peer.Next(sample.stamp_ns);
    peer.Command(sample.stamp_ns, v);
  }
  const Sample moving = peer.Next(sample.stamp_ns);
  REQUIRE(moving.status == 0);
  CHECK(first.observation.p_object_ee.x() - moving.observation.p_object_ee.x() > 0.01);
  // 0.75 s of wall time is 3 s of robot time: 15 watchdogs.
  std::this_thread::sleep_for(std::chrono::milliseconds(750));
  const Sample a = peer.Next(moving.stamp_ns);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const Sample b = peer.Next(a.stamp_ns);
  REQUIRE(b.status == 0);
  CHECK(b.step > a.step);  // the robot kept stepping, with zero velocity
  CHECK((b.observation.p_object_ee - a.observation.p_object_ee).norm() < 1e-3);
  CHECK(b.stamp_ns > a.stamp_ns);
  // A new episode starts after the last stamp.
  const Reply again = peer.Reset(2, 22, "drawer");
  REQUIRE(again.accepted);
  CHECK(again.first_stamp_ns > b.stamp_ns);
  // It waits between ticks instead of spinning: a few wakeups per step
  // (a tick, a command, a status or republish timeout), not thousands.
  const DdsRobotServerSummary summary = server.Stop();
  CHECK(summary.steps >= b.step);
  CHECK(summary.wakeups < 10 * summary.steps + 100);
}

TEST_CASE("a frozen robot steps and publishes nothing until cleared, then goes on from where it was",
          "[adapters][dds]") {
  DdsRobotServerConfig config = ServerConfig(47, "cell", DdsRobotMode::kLockStep);
  config.faults.push_back({RobotFaultKind::kFreeze, 0, 2, ""});  // after step 2, until cleared
  ServerThread server(config, "hatch");
  Peer peer(47, "cell");
  REQUIRE(peer.Reset(1, 5, "hatch").accepted);
  Sample sample = peer.Next(0);
  for (int i = 0; i < 2; ++i) {
    peer.Command(sample.stamp_ns, Eigen::Vector3d(0.01, 0.0, 0.0));
    sample = peer.Next(sample.stamp_ns);
  }
  REQUIRE(sample.step == 2u);
  peer.Command(sample.stamp_ns, Eigen::Vector3d(0.01, 0.0, 0.0));  // frozen: not executed
  // Two status samples later (0.5 s apart) the robot is alive and still at step 2.
  peer.WaitStatus([](const Status&) { return true; });
  peer.WaitStatus([](const Status&) { return true; });
  peer.Inject(RobotFaultKind::kClear, 0, 0, "");
  const Sample again = peer.Next(sample.stamp_ns - 1);  // republished after the freeze
  CHECK(again.stamp_ns == sample.stamp_ns);
  CHECK(again.step == 2u);
  peer.Command(again.stamp_ns, Eigen::Vector3d(0.01, 0.0, 0.0));
  CHECK(peer.Next(again.stamp_ns).step == 3u);
  const DdsRobotServerSummary summary = server.Stop();
  CHECK(summary.steps == 3u);
  CHECK(summary.commands_ignored == 1u);
}

TEST_CASE("delayed commands take effect no sooner than the delay and step as undelayed ones",
          "[adapters][dds]") {
  DdsRobotServerConfig config = ServerConfig(48, "cell", DdsRobotMode::kLockStep);
  config.faults.push_back({RobotFaultKind::kDelayCommands, 300, 0, ""});
  ServerThread server(config, "drawer");
  Peer peer(48, "cell");
  REQUIRE(peer.Reset(1, 31, "drawer").accepted);
  const auto reference_factory = FactoryFor("drawer");
  const auto reference = reference_factory->Create();
  reference->Reset(31);
  Sample sample = peer.Next(0);
  const Eigen::Vector3d v(-0.02, 0.01, 0.0);
  const auto sent = Clock::now();
  peer.Command(sample.stamp_ns, v);
  const Sample next = peer.Next(sample.stamp_ns);
  CHECK(Clock::now() - sent >= std::chrono::milliseconds(300));
  CHECK(next.step == 1u);
  CheckSameObservation(next.observation, reference->Step(v).observation);
}

TEST_CASE("dropped state is published again once the drop ends, unchanged", "[adapters][dds]") {
  // Injected from the start (as --fault does), so it is there before the
  // first step: it acts after step 1.
  DdsRobotServerConfig config = ServerConfig(39, "cell", DdsRobotMode::kLockStep);
  config.faults.push_back({RobotFaultKind::kDropState, 400, 1, ""});
  ServerThread server(config, "door");
  Peer peer(39, "cell");
  REQUIRE(peer.Reset(1, 41, "door").accepted);
  const auto reference_factory = FactoryFor("door");
  const auto reference = reference_factory->Create();
  reference->Reset(41);
  Sample sample = peer.Next(0);
  const Eigen::Vector3d v(0.01, 0.0, -0.01);
  const auto sent = Clock::now();  // the drop starts after this command's step
  peer.Command(sample.stamp_ns, v);
  sample = peer.Next(sample.stamp_ns);  // step 1, published before the drop starts
  REQUIRE(sample.step == 1u);
  CheckSameObservation(sample.observation, reference->Step(v).observation);
  peer.Command(sample.stamp_ns, v);  // stepped, but its sample is dropped for 400 ms
  const Sample late = peer.Next(sample.stamp_ns);
  CHECK(Clock::now() - sent >= std::chrono::milliseconds(400));
  CHECK(late.step == 2u);
  CHECK(late.stamp_ns == sample.stamp_ns + 33'333'333);
  CheckSameObservation(late.observation, reference->Step(v).observation);
}

TEST_CASE("bopt-gmm-simbot serves across processes bit for bit and exits at once on an exit fault",
          "[adapters][dds]") {
  SimbotProcess simbot({"--task", "hatch", "--namespace", "proc", "--dds-domain", "50", "--dds-config",
                        dds::LoopbackConfig(), "--fault", "exit:after=3"});
  simbot.WaitForOutput("serving hatch on domain 50 namespace proc (lock-step)\n");
  Peer peer(50, "proc");
  const auto reference_factory = FactoryFor("hatch");
  const auto reference = reference_factory->Create();
  const Reply reply = peer.Reset(1, 77, "hatch");
  REQUIRE(reply.accepted);
  CHECK(SameBits(reply.start, reference->Reset(77).p_object_ee));
  Sample sample = peer.Next(0);
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d v(0.02, -0.01, 0.005);
    peer.Command(sample.stamp_ns, v);
    sample = peer.Next(sample.stamp_ns);
    CheckSameObservation(sample.observation, reference->Step(v).observation);
  }
  peer.Command(sample.stamp_ns, Eigen::Vector3d::Zero());  // the third step: then _exit(3)
  CHECK(simbot.Wait() == 3);
}

TEST_CASE("bopt-gmm-simbot ends a running episode with status 5 and exits 0 on SIGTERM",
          "[adapters][dds]") {
  SimbotProcess simbot({"--task", "drawer", "--namespace", "term", "--dds-domain", "51",
                        "--dds-config", dds::LoopbackConfig()});
  simbot.WaitForOutput("serving drawer on domain 51 namespace term (lock-step)\n");
  Peer peer(51, "term");
  REQUIRE(peer.Reset(1, 3, "drawer").accepted);
  Sample sample = peer.Next(0);
  peer.Command(sample.stamp_ns, Eigen::Vector3d(0.0, 0.0, 0.01));
  sample = peer.Next(sample.stamp_ns);
  simbot.Signal(SIGTERM);
  const Sample last = peer.Next(sample.stamp_ns);
  CHECK(last.status == 5);
  CHECK(last.message == "robot server stopped");
  CHECK(last.step == 1u);
  CHECK(simbot.Wait() == 0);
}

TEST_CASE("bopt-gmm-simbot refuses bad flags with exit code 2", "[adapters][dds]") {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"--task", "drawr"}, {"--namespace", "a b", "--task", "door"},
           {"--fault", "boom", "--task", "door"}, {"--mode", "fast", "--task", "door"}}) {
    SimbotProcess simbot(args);
    CHECK(simbot.Wait() == 2);
  }
}

TEST_CASE("a robot server config names the field it refuses", "[adapters][dds]") {
  DdsRobotServerConfig config;
  std::string error;
  CHECK(config.IsValid(&error));
  config.domain_id = 300;
  CHECK_FALSE(config.IsValid(&error));
  CHECK(error == "domain_id must be in 0..232, got 300");
  config = {};
  config.robot_namespace = "cell 1";
  CHECK_FALSE(config.IsValid(&error));
  CHECK(error.find("invalid robot namespace 'cell 1'") == 0);
  config = {};
  config.time_scale = 0.0;
  CHECK_FALSE(config.IsValid(&error));
  config = {};
  config.watchdog = std::chrono::duration<double>(std::nan(""));
  CHECK_FALSE(config.IsValid(&error));
  CHECK(error.find("watchdog") == 0);
  config = {};
  config.faults.push_back({RobotFaultKind::kDropState, 4'000'000, 0, ""});
  CHECK_FALSE(config.IsValid(&error));
  CHECK(error == "faults[0].duration_ms must be <= 3600000, got 4000000");
}

}  // namespace
}  // namespace boptgmm
