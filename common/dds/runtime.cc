#include "common/dds/runtime.h"

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <filesystem>
#include <map>
#include <set>
#include <shared_mutex>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "common/dds/fault_profile.h"
#include "common/security/identity.h"

namespace alongside::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

constexpr int kMaxDomainId = 232;  // Fast DDS default port mapping: 7400 + 250 * domain < 65536

/// The profiles files already loaded in this process (Fast DDS keeps profiles per process).
std::mutex& profiles_mutex() {
  static std::mutex mutex;
  return mutex;
}

void load_profiles_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw DdsError("DDS profiles file '" + path + "' does not exist or is not a regular file");
  }
  std::lock_guard<std::mutex> lock(profiles_mutex());
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // fastdds-notes.md: default QoS reads built-in defaults until load_profiles() has run.
  if (factory->load_profiles() != ReturnCode_t::RETCODE_OK) {
    throw DdsError("Fast DDS load_profiles() failed (check FASTRTPS_DEFAULT_PROFILES_FILE)");
  }
  if (factory->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot load DDS profiles file '" + path + "' (invalid Fast DDS XML)");
  }
}

/// Turns Fast DDS's intra-process delivery off for the process (library settings are global);
/// same-process data would otherwise skip every transport, the fault transport included.
void disable_intraprocess_delivery() {
  namespace xml = eprosima::fastrtps::xmlparser;
  eprosima::fastrtps::LibrarySettingsAttributes settings =
      xml::XMLProfileManager::library_settings();
  if (settings.intraprocess_delivery == eprosima::fastrtps::INTRAPROCESS_OFF) return;
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  xml::XMLProfileManager::library_settings(settings);
}

/// The steady-clock instant blackouts are relative to: the profile's Unix epoch, or now.
std::chrono::steady_clock::time_point fault_epoch(std::int64_t epoch_unix_ns) {
  const auto steady_now = std::chrono::steady_clock::now();
  if (epoch_unix_ns <= 0) return steady_now;
  const auto since_epoch =
      std::chrono::system_clock::now().time_since_epoch() - std::chrono::nanoseconds(epoch_unix_ns);
  return steady_now - std::chrono::duration_cast<std::chrono::steady_clock::duration>(since_epoch);
}

/// The DDS Security properties of a checked identity (Fast DDS's builtin plugins).
void add_security_properties(fdds::DomainParticipantQos& qos,
                             const security::IdentityFiles& files) {
  auto& props = qos.properties().properties();
  const auto add = [&props](const std::string& name, const std::string& value) {
    props.emplace_back(name, value);
  };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  add("dds.sec.auth.plugin", "builtin.PKI-DH");
  add(auth + "identity_ca", "file://" + files.identity_ca);
  add(auth + "identity_certificate", "file://" + files.certificate);
  add(auth + "private_key", "file://" + files.private_key);
  if (!files.crl.empty()) add(auth + "identity_crl", "file://" + files.crl);
  if (std::getenv("SEC_DEBUG_AUTH_ONLY")) return;
  add("dds.sec.access.plugin", "builtin.Access-Permissions");
  add(access + "permissions_ca", "file://" + files.permissions_ca);
  add(access + "governance", "file://" + files.governance);
  add(access + "permissions", "file://" + files.permissions);
  add("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace

SampleOrigin sample_origin(const fdds::SampleInfo& info) {
  SampleOrigin origin;
  std::ostringstream guid;
  guid << info.sample_identity.writer_guid();
  origin.writer_guid = guid.str();
  origin.source_timestamp_ns = info.source_timestamp.to_ns();
  origin.reception_timestamp_ns = info.reception_timestamp.to_ns();
  return origin;
}

std::string ship_partition(std::uint32_t mmsi) { return "mmsi." + std::to_string(mmsi); }

std::string resolve_fault_profile(const ParticipantOptions& options) {
  if (!options.fault_profile.empty()) return options.fault_profile;
  const char* env = std::getenv(kFaultProfileEnv);
  return env != nullptr ? std::string(env) : std::string();
}

std::string resolve_profiles_file(const ParticipantOptions& options) {
  if (!options.profiles_file.empty()) return options.profiles_file;
  const char* env = std::getenv("FASTDDS_DEFAULT_PROFILES_FILE");
  if (env != nullptr && *env != '\0') return env;
  if (!options.fallback_profiles_file.empty()) return options.fallback_profiles_file;
  throw DdsError(
      "no DDS profiles file: give one (--profiles), set FASTDDS_DEFAULT_PROFILES_FILE, or pass "
      "the default deploy/qos/alongside_profiles.xml");
}

namespace detail {

/// Owns the DomainParticipant, its Publisher, Subscriber and Topics.
// ---- Stuck secure peers ------------------------------------------------------------------
//
// Fast DDS 2.9.1 sometimes loses the key exchange between two secured participants that have
// both authenticated each other: each reports the other as discovered, but neither ever
// discovers an endpoint of the other, no error is logged, and the pair stays deaf to each
// other until one of them leaves the domain (measured: about one run in 30 of six
// participants started together, whatever the transport or the discovery protection;
// docs/security.md, "Stuck secure peers"). Left alone, a follower and its vessel could sit
// side by side for hours without a single command getting through.
//
// A secured ParticipantCore therefore watches its peers: an Alongside participant (its
// participant name starts with "alongside") that was discovered kStuckPeerAfter ago and has
// shown no endpoint since is stuck, and the core rejoins the domain: every DataWriter and
// DataReader is deleted, the DomainParticipant is deleted and created again (a new GUID, so a
// new handshake with every peer), and the endpoints are created again with their profiles,
// partitions and listeners. Writes during the rejoin fail (Writer::write returns false, as for
// any lost sample); matched counts drop to 0 and climb again as the peers re-match.

/// Discovered-but-silent time after which a secured peer counts as stuck.
constexpr std::chrono::seconds kStuckPeerAfter{8};
/// The peer of the higher GUID prefix waits this much longer before it rejoins, so that of a
/// stuck pair normally only one side (the lower prefix) leaves the domain.
constexpr std::chrono::seconds kStuckPeerGrace{6};
/// A participant older than this has links worth keeping (a follower coordinating for hours):
/// it waits kStuckPeerOldExtra longer still, so that a young peer (a console just started, a
/// restarted vessel) rejoins first and the old one never drops what works.
constexpr std::chrono::seconds kStuckPeerYoung{60};
constexpr std::chrono::seconds kStuckPeerOldExtra{10};
/// At least this long between two rejoins of one participant.
constexpr std::chrono::seconds kRejoinCooldown{20};

std::string prefix_text(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
  std::ostringstream out;
  out << prefix;
  return out.str();
}

/// DomainParticipantListener of a secured participant: when each remote participant was
/// discovered (after authentication) and whether any of its endpoints has been since.
class PeerWatch final : public fdds::DomainParticipantListener {
 public:
  using Clock = std::chrono::steady_clock;
  using Prefix = eprosima::fastrtps::rtps::GuidPrefix_t;

  struct Stuck {
    std::string prefix;
    std::string name;
    double silent_s = 0.0;
  };

  void on_participant_discovery(
      fdds::DomainParticipant* /*participant*/,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    const Prefix prefix = info.info.m_guid.guidPrefix;
    std::lock_guard<std::mutex> lock(mutex_);
    switch (info.status) {
      case Status::DISCOVERED_PARTICIPANT: {
        Peer& peer = peers_[prefix];
        peer.since = Clock::now();
        peer.name = info.info.m_participantName.to_string();
        break;
      }
      case Status::REMOVED_PARTICIPANT:
      case Status::DROPPED_PARTICIPANT:
        peers_.erase(prefix);
        break;
      default:
        break;
    }
  }
  void on_subscriber_discovery(fdds::DomainParticipant* /*participant*/,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    saw_endpoint(info.info.guid().guidPrefix);
  }
  void on_publisher_discovery(fdds::DomainParticipant* /*participant*/,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    saw_endpoint(info.info.guid().guidPrefix);
  }

  /// The first stuck Alongside peer at `now`, for a local participant of prefix `local`
  /// created at `local_since`; peers in `ignored` (still silent after an earlier rejoin: a
  /// participant without endpoints, not a lost key exchange) are skipped.
  std::optional<Stuck> stuck(Clock::time_point now, const Prefix& local,
                             Clock::time_point local_since, const std::set<std::string>& ignored) {
    const bool young = now - local_since < kStuckPeerYoung;
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [prefix, peer] : peers_) {
      if (peer.endpoints || peer.name.rfind("alongside", 0) != 0) continue;
      const std::string text = prefix_text(prefix);
      if (ignored.count(text) != 0) continue;
      auto wait = local < prefix ? kStuckPeerAfter : kStuckPeerAfter + kStuckPeerGrace;
      if (!young) wait += kStuckPeerGrace + kStuckPeerOldExtra;
      if (now - peer.since >= wait) {
        return Stuck{text, peer.name, std::chrono::duration<double>(now - peer.since).count()};
      }
    }
    return std::nullopt;
  }

  /// Forgets every peer (the participant is about to rejoin as a new one).
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    peers_.clear();
  }

 private:
  struct Peer {
    Clock::time_point since{};
    std::string name;
    bool endpoints = false;
  };

  void saw_endpoint(const Prefix& prefix) {
    std::lock_guard<std::mutex> lock(mutex_);
    // An endpoint may be announced before its participant's discovery callback has run.
    Peer& peer = peers_[prefix];
    if (peer.since == Clock::time_point{}) peer.since = Clock::now();
    peer.endpoints = true;
  }

  std::mutex mutex_;
  std::map<Prefix, Peer> peers_;
};

class ParticipantCore {
 public:
  /// A Writer's or Reader's DDS entity as the core must re-create it after a rejoin: the
  /// owner's pointer slot (WriterCore::writer_ / ReaderCore::reader_) and how it was made.
  struct EndpointSpec {
    std::string topic;
    std::string type_name;
    std::string profile;
    Partitions partitions;
    fdds::DataWriter** writer = nullptr;
    fdds::DataWriterListener* writer_listener = nullptr;
    fdds::DataReader** reader = nullptr;
    fdds::DataReaderListener* reader_listener = nullptr;
  };

  ParticipantCore(const ParticipantOptions& options, std::string profiles_file)
      : domain_id_(options.domain_id), profiles_file_(std::move(profiles_file)) {
    if (domain_id_ < 0 || domain_id_ > kMaxDomainId) {
      throw DdsError("DDS domain id " + std::to_string(domain_id_) + " is outside 0.." +
                     std::to_string(kMaxDomainId));
    }
    load_profiles_file(profiles_file_);
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(options.profile, qos) !=
        ReturnCode_t::RETCODE_OK) {
      throw DdsError("no participant profile '" + options.profile + "' in '" + profiles_file_ +
                     "'");
    }
    configure_security(options, qos);
    fault_profile_ = resolve_fault_profile(options);
    if (fault_profile_.empty() && security_.certificate.empty()) {
      participant_ = factory->create_participant_with_profile(
          static_cast<fdds::DomainId_t>(domain_id_), options.profile);
    } else if (fault_profile_.empty()) {
      qos_ = qos;
      participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain_id_), qos,
                                                 &peer_watch_, fdds::StatusMask::none());
    } else {
      create_faulty_participant(qos);
    }
    if (participant_ == nullptr) {
      if (!security_.certificate.empty()) {
        throw DdsError("Fast DDS refused the security configuration of identity '" +
                       options.identity + "' in '" + options.security_dir + "' (profile '" +
                       options.profile + "', domain " + std::to_string(domain_id_) +
                       "): see the Security error above");
      }
      throw DdsError("cannot create DDS participant from profile '" + options.profile +
                     "' on domain " + std::to_string(domain_id_));
    }
    if (publisher({}) == nullptr || subscriber({}) == nullptr) {
      teardown();
      throw DdsError("cannot create DDS publisher/subscriber on domain " +
                     std::to_string(domain_id_));
    }
    // Secured and without the fault transport (whose delay queue lives with the participant):
    // watch for stuck peers (see "Stuck secure peers" above).
    if (secure() && injector_ == nullptr) watchdog_ = std::thread([this] { watch_peers(); });
  }

  /// Checks the identity's files and adds the security properties to qos; or, insecure, says
  /// so loudly. Throws DdsError when neither or both are asked for.
  void configure_security(const ParticipantOptions& options, fdds::DomainParticipantQos& qos) {
    if (options.insecure && !options.security_dir.empty()) {
      throw DdsError("DDS Security: both insecure mode and security directory '" +
                     options.security_dir + "' given; choose one");
    }
    if (options.insecure) return;
    // As the processes' --insecure flag: ALONGSIDE_INSECURE=1 when no security_dir is given
    // (how CTest runs the tests that are not about security; docs/security.md).
    if (options.security_dir.empty() && security::insecure_from_environment()) return;
    if (options.security_dir.empty()) {
      throw DdsError(
          "DDS Security: no security directory given (--security-dir DIR, made by "
          "deploy/security/make-pki.sh) and insecure mode not asked for (--insecure)");
    }
    if (options.identity.empty()) {
      throw DdsError("DDS Security: no identity given for security directory '" +
                     options.security_dir + "' (--identity NAME, identities/NAME/ in it)");
    }
    try {
      security_ = security::check_identity(options.security_dir, options.identity);
    } catch (const security::SecurityError& e) {
      throw DdsError(std::string("DDS Security: ") + e.what());
    }
    add_security_properties(qos, security_);
    identity_ = options.identity;
    spdlog::info(
        "dds security on: identity={} role={} subject=\"{}\" dir={} certificate valid until {}",
        identity_, security_.role, security_.subject, options.security_dir,
        security_.not_after_utc);
  }

  /// The Publisher of these partitions (one per distinct set), created on first use.
  fdds::Publisher* publisher(const Partitions& partitions) {
    std::lock_guard<std::mutex> lock(mutex_);
    require_participant();
    auto it = publishers_.find(partitions.names);
    if (it != publishers_.end()) return it->second;
    fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
    for (const std::string& name : partitions.names) qos.partition().push_back(name.c_str());
    fdds::Publisher* p = participant_->create_publisher(qos);
    if (p == nullptr) {
      throw DdsError("cannot create DDS publisher for partitions '" + joined(partitions) + "'");
    }
    publishers_.emplace(partitions.names, p);
    return p;
  }

  /// The Subscriber of these partitions, as publisher().
  fdds::Subscriber* subscriber(const Partitions& partitions) {
    std::lock_guard<std::mutex> lock(mutex_);
    require_participant();
    auto it = subscribers_.find(partitions.names);
    if (it != subscribers_.end()) return it->second;
    fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    for (const std::string& name : partitions.names) qos.partition().push_back(name.c_str());
    fdds::Subscriber* s = participant_->create_subscriber(qos);
    if (s == nullptr) {
      throw DdsError("cannot create DDS subscriber for partitions '" + joined(partitions) + "'");
    }
    subscribers_.emplace(partitions.names, s);
    return s;
  }

  static std::string joined(const Partitions& partitions) {
    std::string out;
    for (const std::string& name : partitions.names) out += (out.empty() ? "" : ",") + name;
    return out.empty() ? "(default)" : out;
  }

  bool secure() const { return !security_.certificate.empty(); }
  const std::string& identity() const { return identity_; }
  const std::string& role() const { return security_.role; }

  ~ParticipantCore() {
    if (watchdog_.joinable()) {
      {
        std::lock_guard<std::mutex> lock(watch_mutex_);
        stopping_ = true;
      }
      watch_wake_.notify_all();
      watchdog_.join();
    }
    teardown();
  }

  /// Held shared by every use of a DataWriter or DataReader the core made, exclusively while
  /// it rejoins the domain.
  std::shared_mutex& rejoin_mutex() { return rejoin_mutex_; }

  /// Records an endpoint for re-creation after a rejoin (call with rejoin_mutex() held shared).
  void register_endpoint(const EndpointSpec& spec) {
    std::lock_guard<std::mutex> lock(registry_mutex_);
    endpoints_.push_back(spec);
  }
  /// Forgets the endpoint whose slot is `slot` (a writer or reader slot).
  void unregister_endpoint(const void* slot) {
    std::lock_guard<std::mutex> lock(registry_mutex_);
    for (auto it = endpoints_.begin(); it != endpoints_.end(); ++it) {
      if (static_cast<const void*>(it->writer) == slot ||
          static_cast<const void*>(it->reader) == slot) {
        endpoints_.erase(it);
        return;
      }
    }
  }
  /// How many times this participant rejoined the domain.
  int rejoins() const { return rejoins_.load(); }

  /// Loads the fault profile and creates the participant from `qos` with the fault transport
  /// as its only transport (docs/fault_injection.md). Throws DdsError naming file:line:field.
  void create_faulty_participant(fdds::DomainParticipantQos& qos) {
    faults::FaultProfile profile;
    try {
      profile = load_fault_profile(fault_profile_);
    } catch (const FaultProfileError& e) {
      throw DdsError(std::string("fault profile rejected: ") + e.what());
    }
    injector_ = std::make_shared<FaultInjector>(
        engine_config(profile), fault_epoch(profile.epoch_unix_ns()),
        "domain " + std::to_string(domain_id_) + " profile " + fault_profile_);
    disable_intraprocess_delivery();  // before the participant exists (fastdds-notes.md)
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.clear();
    qos.transport().user_transports.push_back(
        std::make_shared<FaultTransportDescriptor>(injector_));
    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
        static_cast<fdds::DomainId_t>(domain_id_), qos, secure() ? &peer_watch_ : nullptr,
        fdds::StatusMask::none());
    if (participant_ != nullptr) {
      spdlog::info(
          "fault injection active: profile={} domain={} rules={} include_discovery={} seed={} "
          "(UDPv4 fault transport only, intra-process delivery and data-sharing off)",
          fault_profile_, domain_id_, profile.rule_size(), profile.include_discovery(),
          profile.seed());
    }
  }

  const std::string& fault_profile() const { return fault_profile_; }
  const std::shared_ptr<FaultInjector>& injector() const { return injector_; }
  ParticipantCore(const ParticipantCore&) = delete;
  ParticipantCore& operator=(const ParticipantCore&) = delete;

  fdds::TypeSupport register_type(fdds::TypeSupport type) {
    std::lock_guard<std::mutex> lock(mutex_);
    require_participant();
    const std::string name = type.get_type_name();
    fdds::TypeSupport existing = participant_->find_type(name);
    if (!existing.empty()) return existing;
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register DDS type '" + name + "'");
    }
    types_.push_back(type);
    return type;
  }

  /// The topic of that name, created with default topic QoS on first use.
  fdds::Topic* topic(const std::string& name, const std::string& type_name) {
    std::lock_guard<std::mutex> lock(mutex_);
    require_participant();
    auto it = topics_.find(name);
    if (it != topics_.end()) {
      if (it->second->get_type_name() != type_name) {
        throw DdsError("DDS topic '" + name + "' exists with type '" + it->second->get_type_name() +
                       "', not '" + type_name + "'");
      }
      return it->second;
    }
    fdds::Topic* created = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (created == nullptr) {
      throw DdsError("cannot create DDS topic '" + name + "' of type '" + type_name + "'");
    }
    topics_.emplace(name, created);
    return created;
  }

  fdds::DataWriter* create_writer(const std::string& topic_name, const std::string& type_name,
                                  const std::string& profile, const Partitions& partitions,
                                  fdds::DataWriterListener* listener) {
    fdds::Topic* t = topic(topic_name, type_name);
    fdds::Publisher* publisher_ = publisher(partitions);
    fdds::DataWriterQos qos;
    if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("no data_writer profile '" + profile + "' in '" + profiles_file_ + "'");
    }
    fdds::DataWriter* w = nullptr;
    if (injector_ == nullptr) {
      w = publisher_->create_datawriter_with_profile(t, profile, listener);
    } else {
      qos.data_sharing().off();  // data-sharing would bypass the fault transport
      w = publisher_->create_datawriter(t, qos, listener);
    }
    if (w == nullptr) {
      throw DdsError("cannot create DDS writer on topic '" + topic_name + "' from profile '" +
                     profile + "' in partitions '" + joined(partitions) + "'" +
                     (secure() ? " (identity '" + identity_ + "' may not publish there?)" : ""));
    }
    if (injector_ != nullptr)
      injector_->register_endpoint(entity_id_value(w->guid().entityId.value), topic_name);
    return w;
  }

  fdds::DataReader* create_reader(const std::string& topic_name, const std::string& type_name,
                                  const std::string& profile, const Partitions& partitions,
                                  fdds::DataReaderListener* listener) {
    fdds::Topic* t = topic(topic_name, type_name);
    fdds::Subscriber* subscriber_ = subscriber(partitions);
    fdds::DataReaderQos qos;
    if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("no data_reader profile '" + profile + "' in '" + profiles_file_ + "'");
    }
    fdds::DataReader* r = nullptr;
    if (injector_ == nullptr) {
      r = subscriber_->create_datareader_with_profile(t, profile, listener);
    } else {
      qos.data_sharing().off();  // data-sharing would bypass the fault transport
      r = subscriber_->create_datareader(t, qos, listener);
    }
    if (r == nullptr) {
      throw DdsError("cannot create DDS reader on topic '" + topic_name + "' from profile '" +
                     profile + "' in partitions '" + joined(partitions) + "'" +
                     (secure() ? " (identity '" + identity_ + "' may not subscribe there?)" : ""));
    }
    if (injector_ != nullptr)
      injector_->register_endpoint(entity_id_value(r->guid().entityId.value), topic_name);
    return r;
  }

  void delete_writer(fdds::DataWriter* writer) {
    if (writer != nullptr)
      const_cast<fdds::Publisher*>(writer->get_publisher())->delete_datawriter(writer);
  }
  void delete_reader(fdds::DataReader* reader) {
    if (reader != nullptr)
      const_cast<fdds::Subscriber*>(reader->get_subscriber())->delete_datareader(reader);
  }

  int domain_id() const { return domain_id_; }
  const std::string& profiles_file() const { return profiles_file_; }

 private:
  /// Throws DdsError when a failed rejoin left no participant (call with mutex_ held).
  void require_participant() const {
    if (participant_ == nullptr) {
      throw DdsError("DDS participant of identity '" + identity_ + "' on domain " +
                     std::to_string(domain_id_) + " was lost in a failed rejoin");
    }
  }

  /// The watchdog thread of a secured participant: every 0.5 s, rejoins the domain when a peer
  /// is stuck (see "Stuck secure peers" above), at most once per kRejoinCooldown.
  void watch_peers() {
    std::unique_lock<std::mutex> lock(watch_mutex_);
    auto last_rejoin = PeerWatch::Clock::now() - kRejoinCooldown;
    std::set<std::string> ignored;
    while (
        !watch_wake_.wait_for(lock, std::chrono::milliseconds(500), [this] { return stopping_; })) {
      const auto now = PeerWatch::Clock::now();
      if (now - last_rejoin < kRejoinCooldown) continue;
      eprosima::fastrtps::rtps::GuidPrefix_t local;
      PeerWatch::Clock::time_point local_since;
      {
        std::lock_guard<std::mutex> guard(mutex_);
        if (participant_ == nullptr) continue;
        local = participant_->guid().guidPrefix;
        local_since = created_;
      }
      const std::optional<PeerWatch::Stuck> stuck =
          peer_watch_.stuck(now, local, local_since, ignored);
      if (!stuck) continue;
      // A peer still silent after an earlier rejoin has no endpoints: do not rejoin for it again.
      if (rejoined_for_.count(stuck->prefix) != 0) {
        ignored.insert(stuck->prefix);
        spdlog::warn(
            "dds: peer {} (participant name \"{}\") still shows no endpoint {:.1f} s after a "
            "rejoin: taken for a participant without endpoints, not rejoining for it again",
            stuck->prefix, stuck->name, stuck->silent_s);
        continue;
      }
      lock.unlock();
      rejoin(*stuck);
      lock.lock();
      last_rejoin = PeerWatch::Clock::now();
    }
  }

  /// Deletes every endpoint and the DomainParticipant, creates them again (see "Stuck secure
  /// peers" above). Runs on the watchdog thread only.
  void rejoin(const PeerWatch::Stuck& stuck) {
    const int n = rejoins_.load() + 1;
    spdlog::warn(
        "dds: secured peer {} (participant name \"{}\") authenticated {:.1f} s ago but none of "
        "its endpoints was ever discovered (the Fast DDS 2.9.1 lost key exchange, "
        "docs/security.md): identity '{}' rejoins the domain as a new participant (rejoin {})",
        stuck.prefix, stuck.name, stuck.silent_s, identity_, n);
    std::unique_lock<std::shared_mutex> exclusive(rejoin_mutex_);
    std::lock_guard<std::mutex> registry(registry_mutex_);
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    // 1. Endpoints: tell each listener it lost its matches, then delete the entity.
    for (EndpointSpec& e : endpoints_) {
      if (e.writer != nullptr && *e.writer != nullptr) {
        fdds::DataWriter* w = *e.writer;
        w->set_listener(nullptr);
        if (e.writer_listener != nullptr) e.writer_listener->on_publication_matched(w, {});
        const_cast<fdds::Publisher*>(w->get_publisher())->delete_datawriter(w);
        *e.writer = nullptr;
      }
      if (e.reader != nullptr && *e.reader != nullptr) {
        fdds::DataReader* r = *e.reader;
        r->set_listener(nullptr);
        if (e.reader_listener != nullptr) e.reader_listener->on_subscription_matched(r, {});
        const_cast<fdds::Subscriber*>(r->get_subscriber())->delete_datareader(r);
        *e.reader = nullptr;
      }
    }
    // 2. The participant, with its publishers, subscribers and topics.
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (participant_ != nullptr) {
        rejoined_for_.insert(stuck.prefix);
        participant_->delete_contained_entities();
        factory->delete_participant(participant_);
        participant_ = nullptr;
      }
      publishers_.clear();
      subscribers_.clear();
      topics_.clear();
      peer_watch_.clear();
      // 3. A new participant (a new GUID) with the same QoS, and the same types.
      participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain_id_), qos_,
                                                 &peer_watch_, fdds::StatusMask::none());
      created_ = PeerWatch::Clock::now();
      if (participant_ == nullptr) {
        spdlog::error(
            "dds: rejoin {} failed: Fast DDS refused to create the participant again; identity "
            "'{}' has no DDS link until the process restarts",
            n, identity_);
        rejoins_.store(n);
        return;
      }
      for (fdds::TypeSupport& t : types_) {
        if (t.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
          spdlog::error("dds: rejoin {}: cannot register type '{}' again", n, t.get_type_name());
        }
      }
    }
    // 4. The endpoints again, as they were made.
    int made = 0;
    for (EndpointSpec& e : endpoints_) {
      try {
        if (e.writer != nullptr) {
          *e.writer =
              create_writer(e.topic, e.type_name, e.profile, e.partitions, e.writer_listener);
        } else if (e.reader != nullptr) {
          *e.reader =
              create_reader(e.topic, e.type_name, e.profile, e.partitions, e.reader_listener);
        }
        ++made;
      } catch (const std::exception& ex) {
        spdlog::error("dds: rejoin {}: {}", n, ex.what());
      }
    }
    rejoins_.store(n);
    spdlog::info("dds: rejoin {} done: participant {} with {} of {} endpoints", n,
                 prefix_text(participant_->guid().guidPrefix), made, endpoints_.size());
  }

  void teardown() noexcept {
    if (participant_ == nullptr) return;
    // Drain the delay queue while Fast DDS's sender and receiver resources still exist.
    if (injector_ != nullptr) injector_->stop();
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    participant_ = nullptr;
  }

  const int domain_id_;
  const std::string profiles_file_;
  std::string fault_profile_;
  std::shared_ptr<FaultInjector> injector_;
  std::mutex mutex_;
  fdds::DomainParticipant* participant_ = nullptr;
  std::map<std::vector<std::string>, fdds::Publisher*> publishers_;
  std::map<std::vector<std::string>, fdds::Subscriber*> subscribers_;
  std::map<std::string, fdds::Topic*> topics_;
  security::IdentityFiles security_;  ///< certificate empty: insecure
  std::string identity_;
  // Stuck secure peers (see above): the QoS to create the participant again with, its types,
  // its endpoints, and the watchdog.
  fdds::DomainParticipantQos qos_;
  PeerWatch::Clock::time_point created_ = PeerWatch::Clock::now();
  std::vector<fdds::TypeSupport> types_;
  PeerWatch peer_watch_;
  std::shared_mutex rejoin_mutex_;
  std::mutex registry_mutex_;
  std::vector<EndpointSpec> endpoints_;
  std::set<std::string> rejoined_for_;
  std::atomic<int> rejoins_{0};
  std::mutex watch_mutex_;
  std::condition_variable watch_wake_;
  bool stopping_ = false;
  std::thread watchdog_;
};

// ---- StatusWaiter -----------------------------------------------------------------------

bool StatusWaiter::wait_for(const std::function<bool(const LinkStats&)>& pred,
                            std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return pred(stats); });
}

void StatusWaiter::notify() {
  // Taking the lock orders the (atomic) update before a waiter's predicate check, so no
  // wake-up is lost between its check and its wait.
  { std::lock_guard<std::mutex> lock(mutex_); }
  changed_.notify_all();
}

// ---- WriterListener ---------------------------------------------------------------------

void WriterListener::on_publication_matched(fdds::DataWriter* /*writer*/,
                                            const fdds::PublicationMatchedStatus& info) {
  status_.stats.matched.store(info.current_count);
  status_.notify();
}

void WriterListener::on_offered_deadline_missed(fdds::DataWriter* /*writer*/,
                                                const fdds::OfferedDeadlineMissedStatus& status) {
  status_.stats.deadline_missed.fetch_add(
      static_cast<std::uint64_t>(status.total_count_change > 0 ? status.total_count_change : 1));
  status_.notify();
}

void WriterListener::on_offered_incompatible_qos(
    fdds::DataWriter* /*writer*/, const fdds::OfferedIncompatibleQosStatus& /*status*/) {
  status_.stats.incompatible_qos.fetch_add(1);
  status_.notify();
}

void WriterListener::on_liveliness_lost(fdds::DataWriter* /*writer*/,
                                        const fdds::LivelinessLostStatus& status) {
  status_.stats.liveliness_lost.fetch_add(
      static_cast<std::uint64_t>(status.total_count_change > 0 ? status.total_count_change : 1));
  status_.notify();
}

// ---- ReaderListenerBase -----------------------------------------------------------------

void ReaderListenerBase::on_data_available(fdds::DataReader* reader) {
  try {
    const std::uint64_t taken = take_all(*reader);
    status_.stats.samples_received.fetch_add(taken);
  } catch (...) {  // nothing may escape into Fast DDS's thread
    status_.stats.listener_errors.fetch_add(1);
  }
  status_.notify();
}

void ReaderListenerBase::on_subscription_matched(fdds::DataReader* /*reader*/,
                                                 const fdds::SubscriptionMatchedStatus& info) {
  status_.stats.matched.store(info.current_count);
  status_.notify();
}

void ReaderListenerBase::on_requested_deadline_missed(
    fdds::DataReader* /*reader*/, const fdds::RequestedDeadlineMissedStatus& status) {
  status_.stats.deadline_missed.fetch_add(
      static_cast<std::uint64_t>(status.total_count_change > 0 ? status.total_count_change : 1));
  status_.notify();
}

void ReaderListenerBase::on_requested_incompatible_qos(
    fdds::DataReader* /*reader*/, const fdds::RequestedIncompatibleQosStatus& /*status*/) {
  status_.stats.incompatible_qos.fetch_add(1);
  status_.notify();
}

void ReaderListenerBase::on_sample_lost(fdds::DataReader* /*reader*/,
                                        const fdds::SampleLostStatus& status) {
  status_.stats.samples_lost.fetch_add(
      static_cast<std::uint64_t>(status.total_count_change > 0 ? status.total_count_change : 1));
  status_.notify();
}

void ReaderListenerBase::on_sample_rejected(fdds::DataReader* /*reader*/,
                                            const fdds::SampleRejectedStatus& status) {
  status_.stats.samples_rejected.fetch_add(
      static_cast<std::uint64_t>(status.total_count_change > 0 ? status.total_count_change : 1));
  status_.notify();
}

void ReaderListenerBase::on_liveliness_changed(fdds::DataReader* /*reader*/,
                                               const fdds::LivelinessChangedStatus& status) {
  status_.stats.liveliness_changes.fetch_add(1);
  status_.stats.alive_writers.store(status.alive_count);
  status_.notify();
}

// ---- WriterCore / ReaderCore ------------------------------------------------------------

WriterCore::WriterCore(std::shared_ptr<ParticipantCore> participant, const std::string& topic,
                       fdds::TypeSupport type, const std::string& profile,
                       const Partitions& partitions)
    : participant_(std::move(participant)), topic_(topic) {
  std::shared_lock<std::shared_mutex> lock(participant_->rejoin_mutex());
  writer_ =
      participant_->create_writer(topic, type.get_type_name(), profile, partitions, &listener_);
  ParticipantCore::EndpointSpec spec{topic, type.get_type_name(), profile, partitions};
  spec.writer = &writer_;
  spec.writer_listener = &listener_;
  participant_->register_endpoint(spec);
}

WriterCore::~WriterCore() {
  std::shared_lock<std::shared_mutex> lock(participant_->rejoin_mutex());
  participant_->unregister_endpoint(&writer_);
  if (writer_ == nullptr) return;  // a rejoin failed to make it again
  writer_->set_listener(nullptr);
  participant_->delete_writer(writer_);
}

bool WriterCore::write(void* sample) {
  // Never waits for a rejoin: a sample written meanwhile is lost, as on a broken link.
  std::shared_lock<std::shared_mutex> lock(participant_->rejoin_mutex(), std::try_to_lock);
  if (!lock.owns_lock() || writer_ == nullptr) return false;
  return writer_->write(sample);
}

bool WriterCore::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
  std::shared_lock<std::shared_mutex> lock(participant_->rejoin_mutex(), std::try_to_lock);
  if (!lock.owns_lock() || writer_ == nullptr) return false;
  const auto ms = timeout.count();
  const eprosima::fastrtps::Duration_t max_wait(
      static_cast<std::int32_t>(ms / 1000), static_cast<std::uint32_t>((ms % 1000) * 1'000'000));
  return writer_->wait_for_acknowledgments(max_wait) ==
         eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
}

ReaderCore::ReaderCore(std::shared_ptr<ParticipantCore> participant, const std::string& topic,
                       fdds::TypeSupport type, const std::string& profile,
                       const Partitions& partitions, fdds::DataReaderListener* listener)
    : participant_(std::move(participant)), topic_(topic) {
  std::shared_lock<std::shared_mutex> lock(participant_->rejoin_mutex());
  reader_ = participant_->create_reader(topic, type.get_type_name(), profile, partitions, listener);
  ParticipantCore::EndpointSpec spec{topic, type.get_type_name(), profile, partitions};
  spec.reader = &reader_;
  spec.reader_listener = listener;
  participant_->register_endpoint(spec);
}

ReaderCore::~ReaderCore() {
  std::shared_lock<std::shared_mutex> lock(participant_->rejoin_mutex());
  participant_->unregister_endpoint(&reader_);
  if (reader_ == nullptr) return;  // a rejoin failed to make it again
  reader_->set_listener(nullptr);
  participant_->delete_reader(reader_);
}

}  // namespace detail

// ---- Participant ------------------------------------------------------------------------

Participant::Participant(const ParticipantOptions& options)
    : core_(std::make_shared<detail::ParticipantCore>(options, resolve_profiles_file(options))) {}

Participant::~Participant() = default;

int Participant::domain_id() const { return core_->domain_id(); }

const std::string& Participant::profiles_file() const { return core_->profiles_file(); }

const std::string& Participant::fault_profile() const { return core_->fault_profile(); }

bool Participant::secure() const { return core_->secure(); }

const std::string& Participant::identity() const { return core_->identity(); }

const std::string& Participant::role() const { return core_->role(); }

Partitions Participant::partition(const std::string& name) const {
  if (!core_->secure()) return {};
  return Partitions{{name}};
}

std::optional<FaultCounters> Participant::fault_counters() const {
  if (core_->injector() == nullptr) return std::nullopt;
  return core_->injector()->counters();
}

fdds::TypeSupport Participant::register_type_support(fdds::TypeSupport type) {
  return core_->register_type(std::move(type));
}

}  // namespace alongside::dds
