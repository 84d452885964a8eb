#include "dds_entities.h"

#include <limits>
#include <map>
#include <mutex>
#include <utility>

#include "boptgmm/domain/errors.h"

namespace boptgmm::dds {
namespace {

constexpr dds_duration_t kLivelinessLease = DDS_SECS(1);

// Explicitly created domains of this process, shared by its participants:
// deleting a domain deletes every participant in it, so the last participant
// that used it deletes it.
struct SharedDomain {
  Entity domain;
  std::string config;
  int users = 0;
};

std::mutex& DomainMutex() {
  static std::mutex mutex;
  return mutex;
}

std::map<int, SharedDomain>& Domains() {
  static std::map<int, SharedDomain> domains;
  return domains;
}

std::string DomainText(int domain_id) { return "domain " + std::to_string(domain_id); }

Qos WithHistory(bool reliable, int depth) {
  Qos qos;
  dds_qset_reliability(qos.get(), reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_MSECS(100));
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(qos.get(), 1, &xcdr1);
  return qos;
}

bool IsTokenStart(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}

bool IsTokenChar(char c) { return IsTokenStart(c) || (c >= '0' && c <= '9'); }

// The QoS of the profile `topic` was made with.
Qos ProfileOf(const Topic& topic) {
  if (topic.profile() == nullptr) {
    throw InvalidArgument("topic '" + topic.name() +
                          "' was made without a QoS profile: pass the reader's or writer's QoS");
  }
  return topic.profile()();
}

}  // namespace

dds_return_t Check(dds_return_t code, std::string_view what, std::string_view where) {
  if (code >= 0) return code;
  throw DdsError(std::string(what) + " (" + std::string(where) + "): " + dds_strretcode(code));
}

bool IsValidNamespace(std::string_view robot_namespace, std::string* error) {
  const auto fail = [&](const std::string& why) {
    if (error != nullptr) {
      *error = "invalid robot namespace '" + std::string(robot_namespace) + "': " + why;
    }
    return false;
  };
  if (robot_namespace.size() > 200) return fail("longer than 200 characters");
  std::string_view rest = robot_namespace;
  if (!rest.empty() && rest.front() == '/') rest.remove_prefix(1);
  if (rest.empty()) return true;  // the root namespace
  if (rest.back() == '/') return fail("it ends with '/'");
  std::size_t token_start = 0;
  for (std::size_t i = 0; i <= rest.size(); ++i) {
    if (i == rest.size() || rest[i] == '/') {
      if (i == token_start) return fail("it has an empty name between two '/'");
      token_start = i + 1;
      continue;
    }
    const char c = rest[i];
    if (i == token_start && !IsTokenStart(c)) {
      return fail("each name must start with a letter or '_', not '" + std::string(1, c) + "'");
    }
    if (!IsTokenChar(c)) {
      return fail("'" + std::string(1, c) +
                  "' is not allowed (letters, digits, '_' and '/' only)");
    }
  }
  return true;
}

std::string TopicName(std::string_view robot_namespace, std::string_view name) {
  std::string error;
  if (!IsValidNamespace(robot_namespace, &error)) throw InvalidArgument(error);
  if (!robot_namespace.empty() && robot_namespace.front() == '/') robot_namespace.remove_prefix(1);
  std::string topic = "rt/";
  if (!robot_namespace.empty()) {
    topic += robot_namespace;
    topic += '/';
  }
  topic += name;
  return topic;
}

std::string LoopbackConfig() {
  // Linux's "lo" carries multicast but does not advertise it, hence the
  // override; discovery is multicast (SPDP) on it, data unicast.
  return "<CycloneDDS><Domain><General><Interfaces>"
         "<NetworkInterface name=\"lo\" multicast=\"true\"/>"
         "</Interfaces><AllowMulticast>spdp</AllowMulticast></General></Domain></CycloneDDS>";
}

Entity::~Entity() {
  if (handle_ > 0) dds_delete(handle_);  // an already deleted child returns an error: harmless
}

Entity::Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = std::exchange(other.handle_, 0);
  }
  return *this;
}

Qos::Qos() : qos_(dds_create_qos()) {
  if (!qos_) throw DdsError("cannot create a DDS QoS object: out of memory");
}

Qos StateQos() { return WithHistory(/*reliable=*/false, 1); }

Qos CommandQos() { return WithHistory(/*reliable=*/true, 1); }

Qos ControlQos() { return WithHistory(/*reliable=*/true, 8); }

Qos StatusQos() {
  Qos qos = WithHistory(/*reliable=*/true, 1);
  dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, kLivelinessLease);
  return qos;
}

Qos HeartbeatQos() {
  Qos qos = WithHistory(/*reliable=*/false, 1);
  dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, kLivelinessLease);
  return qos;
}

Participant::Participant(int domain_id, const std::string& config) : domain_id_(domain_id) {
  // DDS domain ids are 0..232 (the port mapping of the RTPS spec).
  if (domain_id < 0 || domain_id > 232) {
    throw InvalidArgument("DDS domain id " + std::to_string(domain_id) +
                          " is outside 0..232");
  }
  if (!config.empty()) {
    std::lock_guard<std::mutex> lock(DomainMutex());
    SharedDomain& shared = Domains()[domain_id];
    if (shared.users == 0) {
      const dds_entity_t domain =
          dds_create_domain(static_cast<dds_domainid_t>(domain_id), config.c_str());
      if (domain < 0) {
        Domains().erase(domain_id);
        // Cyclone says why (an unknown element, a file it cannot read, an
        // interface that does not exist) only on its own log, not in the code.
        throw DdsError("cannot create the DDS domain with the given Cyclone configuration (" +
                       DomainText(domain_id) + ", configuration '" + config +
                       "'): Cyclone refused it (" + dds_strretcode(domain) +
                       "); its reason is the line it logged just above");
      }
      shared.domain = Entity(domain);
      shared.config = config;
    } else if (shared.config != config) {
      throw DdsError("cannot configure " + DomainText(domain_id) + " with '" + config +
                     "': this process already uses it with '" + shared.config + "'");
    }
    ++shared.users;
    holds_domain_ = true;
  }
  const dds_entity_t participant =
      dds_create_participant(static_cast<dds_domainid_t>(domain_id), nullptr, nullptr);
  if (participant < 0) {
    ReleaseDomain();
    Check(participant, "cannot create a DDS participant", DomainText(domain_id));
  }
  participant_ = Entity(participant);
}

Participant::~Participant() {
  participant_ = Entity();
  ReleaseDomain();
}

void Participant::ReleaseDomain() noexcept {
  if (!holds_domain_) return;
  holds_domain_ = false;
  std::lock_guard<std::mutex> lock(DomainMutex());
  auto it = Domains().find(domain_id_);
  if (it != Domains().end() && --it->second.users == 0) Domains().erase(it);
}

Topic::Topic(const Participant& participant, const dds_topic_descriptor_t& descriptor,
             std::string name, const Qos& qos)
    : name_(std::move(name)), descriptor_(&descriptor), domain_id_(participant.domain_id()) {
  const dds_entity_t topic =
      dds_create_topic(participant.get(), descriptor_, name_.c_str(), qos.get(), nullptr);
  Check(topic, std::string("cannot create topic '") + name_ + "' of type " + descriptor_->m_typename,
        DomainText(domain_id_));
  topic_ = Entity(topic);
}

Topic::Topic(const Participant& participant, const dds_topic_descriptor_t& descriptor,
             std::string name, Qos (*qos_profile)())
    : Topic(participant, descriptor, std::move(name), qos_profile()) {
  profile_ = qos_profile;
}

ProtocolTopics::ProtocolTopics(const Participant& participant, std::string_view robot_namespace)
    : cmd_twist(participant, geometry_msgs_msg_dds__TwistStamped__desc,
                TopicName(robot_namespace, "cmd_twist"), CommandQos),
      ee_pose(participant, geometry_msgs_msg_dds__PoseStamped__desc,
              TopicName(robot_namespace, "ee_pose"), StateQos),
      wrench(participant, geometry_msgs_msg_dds__WrenchStamped__desc,
             TopicName(robot_namespace, "wrench"), StateQos),
      episode_state(participant, boptgmm_msgs_msg_dds__EpisodeState__desc,
                    TopicName(robot_namespace, "episode_state"), StateQos),
      reset_request(participant, boptgmm_msgs_msg_dds__ResetRequest__desc,
                    TopicName(robot_namespace, "reset_request"), ControlQos),
      reset_reply(participant, boptgmm_msgs_msg_dds__ResetReply__desc,
                  TopicName(robot_namespace, "reset_reply"), ControlQos),
      robot_status(participant, boptgmm_msgs_msg_dds__RobotStatus__desc,
                   TopicName(robot_namespace, "robot_status"), StatusQos),
      heartbeat(participant, boptgmm_msgs_msg_dds__Heartbeat__desc,
                TopicName(robot_namespace, "heartbeat"), HeartbeatQos),
      fault_injection(participant, boptgmm_msgs_msg_dds__FaultInjection__desc,
                      TopicName(robot_namespace, "fault_injection"), ControlQos) {}

Writer::Writer(const Participant& participant, const Topic& topic)
    : Writer(participant, topic, ProfileOf(topic)) {}

Reader::Reader(const Participant& participant, const Topic& topic)
    : Reader(participant, topic, ProfileOf(topic)) {}

Writer::Writer(const Participant& participant, const Topic& topic, const Qos& qos)
    : topic_name_(topic.name()) {
  const dds_entity_t writer = dds_create_writer(participant.get(), topic.get(), qos.get(), nullptr);
  Check(writer, "cannot create a writer on topic '" + topic_name_ + "'",
        DomainText(topic.domain_id()));
  writer_ = Entity(writer);
}

Reader::Reader(const Participant& participant, const Topic& topic, const Qos& qos)
    : topic_name_(topic.name()) {
  const dds_entity_t reader = dds_create_reader(participant.get(), topic.get(), qos.get(), nullptr);
  Check(reader, "cannot create a reader on topic '" + topic_name_ + "'",
        DomainText(topic.domain_id()));
  reader_ = Entity(reader);
}

int Reader::Take(void* sample, dds_sample_info_t* info) const noexcept {
  dds_sample_info_t local_info;
  dds_sample_info_t* const out_info = info != nullptr ? info : &local_info;
  for (;;) {
    void* buffer[1] = {sample};
    const dds_return_t n = dds_take(reader_.get(), buffer, out_info, 1, 1);
    if (n <= 0) return static_cast<int>(n);
    if (out_info->valid_data) return 1;
  }
}

WaitSet::WaitSet(const Participant& participant) : domain_id_(participant.domain_id()) {
  const dds_entity_t waitset = dds_create_waitset(participant.get());
  Check(waitset, "cannot create a DDS waitset", DomainText(domain_id_));
  waitset_ = Entity(waitset);
}

void WaitSet::AttachData(const Reader& reader) {
  const std::string where = "topic '" + reader.topic_name() + "', " + DomainText(domain_id_);
  const dds_entity_t condition = dds_create_readcondition(reader.get(), DDS_ANY_STATE);
  Check(condition, "cannot create a read condition", where);
  conditions_.emplace_back(condition);
  Check(dds_waitset_attach(waitset_.get(), condition, 0), "cannot attach a read condition", where);
}

void WaitSet::AttachStatus(dds_entity_t entity, std::uint32_t mask, const std::string& topic_name) {
  const std::string where = "topic '" + topic_name + "', " + DomainText(domain_id_);
  Check(dds_set_status_mask(entity, mask), "cannot enable statuses", where);
  Check(dds_waitset_attach(waitset_.get(), entity, 0), "cannot attach an entity's status", where);
}

int WaitSet::Wait(std::int64_t timeout_ns) const noexcept {
  return static_cast<int>(dds_waitset_wait(waitset_.get(), nullptr, 0, timeout_ns));
}

int AliveWriters(const Reader& reader) noexcept {
  dds_liveliness_changed_status_t status{};
  const dds_return_t code = dds_get_liveliness_changed_status(reader.get(), &status);
  if (code < 0) return static_cast<int>(code);
  return static_cast<int>(status.alive_count);
}

int MatchedReaders(const Writer& writer) noexcept {
  dds_publication_matched_status_t status{};
  const dds_return_t code = dds_get_publication_matched_status(writer.get(), &status);
  if (code < 0) return static_cast<int>(code);
  return static_cast<int>(status.current_count);
}

std::int64_t ToNanoseconds(const builtin_interfaces_msg_dds__Time_& stamp) noexcept {
  return static_cast<std::int64_t>(stamp.sec) * 1'000'000'000 +
         static_cast<std::int64_t>(stamp.nanosec);
}

builtin_interfaces_msg_dds__Time_ ToStamp(std::int64_t nanoseconds) noexcept {
  constexpr std::int64_t kPerSecond = 1'000'000'000;
  std::int64_t sec = nanoseconds / kPerSecond;
  std::int64_t nanosec = nanoseconds % kPerSecond;
  if (nanosec < 0) {
    nanosec += kPerSecond;
    --sec;
  }
  builtin_interfaces_msg_dds__Time_ stamp{};
  if (sec > std::numeric_limits<std::int32_t>::max()) {
    stamp.sec = std::numeric_limits<std::int32_t>::max();
    stamp.nanosec = static_cast<std::uint32_t>(kPerSecond - 1);
  } else if (sec < std::numeric_limits<std::int32_t>::min()) {
    stamp.sec = std::numeric_limits<std::int32_t>::min();
    stamp.nanosec = 0;
  } else {
    stamp.sec = static_cast<std::int32_t>(sec);
    stamp.nanosec = static_cast<std::uint32_t>(nanosec);
  }
  return stamp;
}

}  // namespace boptgmm::dds
