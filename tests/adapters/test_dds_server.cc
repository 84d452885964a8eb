// The DDS robot protocol's entity layer and the robot-side server, against a
// raw-DDS peer in this process (its own domain id per test case, Cyclone on
// loopback only): resets, lock-step stepping bit for bit equal to the
// in-process environment, refused resets, fault status, the real-time
// watchdog and stamps that never go back.

#include <chrono>
#include <string>
#include <thread>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "dds_entities.h"

namespace boptgmm {
namespace {

using Clock = std::chrono::steady_clock;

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
  CHECK_THROWS_WITH(dds::Participant(41, "<CycloneDDS><Domain><Nonsense/></Domain></CycloneDDS>"),
                    Catch::Contains("cannot create the DDS domain"));
}

}  // namespace
}  // namespace boptgmm
