#include "common/dds/runtime.h"

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <exception>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>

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
class ParticipantCore {
 public:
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
      participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain_id_), qos);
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

  ~ParticipantCore() { teardown(); }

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
        static_cast<fdds::DomainId_t>(domain_id_), qos);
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
    const std::string name = type.get_type_name();
    fdds::TypeSupport existing = participant_->find_type(name);
    if (!existing.empty()) return existing;
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register DDS type '" + name + "'");
    }
    return type;
  }

  /// The topic of that name, created with default topic QoS on first use.
  fdds::Topic* topic(const std::string& name, const std::string& type_name) {
    std::lock_guard<std::mutex> lock(mutex_);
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
  writer_ =
      participant_->create_writer(topic, type.get_type_name(), profile, partitions, &listener_);
}

WriterCore::~WriterCore() {
  writer_->set_listener(nullptr);
  participant_->delete_writer(writer_);
}

bool WriterCore::write(void* sample) { return writer_->write(sample); }

bool WriterCore::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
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
  reader_ = participant_->create_reader(topic, type.get_type_name(), profile, partitions, listener);
}

ReaderCore::~ReaderCore() {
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
