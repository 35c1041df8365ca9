#pragma once
// alongside::dds runtime: RAII ownership of the Fast DDS 2.9 entity chain for the processes of
// issue 4 (leader, vessel, follower, monitor). QoS comes only from the XML profiles in
// deploy/qos/alongside_profiles.xml, chosen by name; no QoS number appears in C++.
//
//   using PositionWriter = dds::Writer<PositionReport, PositionReportPubSubType>;
//   using PositionReader = dds::Reader<PositionReport, PositionReportPubSubType>;
//   dds::Participant participant({.domain_id = 7, .fallback_profiles_file = kRepoProfiles});
//   PositionWriter out(participant, "alongside/position_report", "position_report_writer");
//   PositionReader in(participant, "alongside/position_report", "position_report_reader");
//   out.wait_for_match(std::chrono::seconds(10));
//   if (!out.write(msg)) { ... }
//   std::optional<PositionReport> got = in.take(std::chrono::milliseconds(500));
//
// Lifetime: a Writer or Reader keeps its participant's entities alive (shared ownership), so it
// may outlive the Participant object it was made from; the DDS participant is torn down
// (delete_contained_entities(), then delete_participant()) when the last of them goes.
//
// Threads: Fast DDS calls listeners on its own threads. Reader listeners never let an
// exception escape (it is counted in LinkStats::listener_errors). A Reader in queue mode keeps
// the newest samples in a bounded queue (the oldest is dropped and counted when full); in
// callback mode the callback runs on the Fast DDS listener thread and must be quick.
// Every method of Writer and Reader is safe to call from any thread.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/dds/fault_transport.h"

namespace alongside::dds {

/// A Fast DDS call failed; what() names the call and the file, profile, topic or domain involved.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Link figures of one Writer or Reader, updated from Fast DDS listener threads. Fields that
/// do not apply to an endpoint (samples_received on a writer, say) stay 0.
struct LinkStats {
  std::atomic<std::uint64_t> samples_received{0};  ///< valid samples taken (reader)
  std::atomic<std::uint64_t> deadline_missed{
      0};  ///< requested (reader) / offered (writer) deadline misses
  std::atomic<std::uint64_t> samples_lost{0};  ///< samples detected lost (reader, on_sample_lost)
  std::atomic<std::uint64_t> samples_rejected{
      0};  ///< samples rejected by the reader's resource limits
  std::atomic<std::uint64_t> liveliness_changes{
      0};                                          ///< writers becoming alive or not alive (reader)
  std::atomic<std::int32_t> alive_writers{0};      ///< writers currently alive (reader)
  std::atomic<std::uint64_t> liveliness_lost{0};   ///< times the writer failed to assert liveliness
  std::atomic<std::uint64_t> incompatible_qos{0};  ///< remote endpoints refused for QoS
  std::atomic<std::int32_t> matched{0};            ///< endpoints currently matched
  std::atomic<std::uint64_t> queue_dropped{0};     ///< samples dropped because the queue was full
  std::atomic<std::uint64_t> listener_errors{0};   ///< exceptions caught inside a listener
};

/// Where the profiles come from and which participant to create.
struct ParticipantOptions {
  /// DDS domain id, 0..232 (the range Fast DDS's default port mapping allows).
  int domain_id = 0;
  /// Participant profile name in the profiles file.
  std::string profile = "alongside_participant";
  /// Profiles file from the command line (e.g. --profiles); empty: not given.
  std::string profiles_file;
  /// Used when profiles_file is empty and FASTDDS_DEFAULT_PROFILES_FILE is unset or empty:
  /// normally the repository's deploy/qos/alongside_profiles.xml, passed by the caller.
  std::string fallback_profiles_file;
  /// Fault profile (.pbtxt, docs/fault_injection.md) from the command line (--fault-profile);
  /// empty: the environment variable ALONGSIDE_FAULT_PROFILE, else no fault injection. When a
  /// profile is active the participant uses the fault transport (over UDPv4) as its only
  /// transport, intra-process delivery is turned off for the whole process, and every Writer
  /// and Reader it creates has data-sharing off (both would bypass the transport).
  std::string fault_profile;
  /// DDS Security (issue 9, docs/security.md). Exactly one of: `security_dir` (the fleet's PKI,
  /// deploy/security/make-pki.sh) with `identity` (identities/<identity>/ in it), or
  /// `insecure` = true. Neither is an error (DdsError): a participant never falls back to
  /// insecure by itself. With security the files are checked first (security::check_identity:
  /// a missing file, an expired or not-yet-valid certificate, another CA, a revoked
  /// certificate or a broken signature throws DdsError naming the file and the problem), then
  /// Fast DDS's builtin PKI-DH, Access-Permissions and AES-GCM-GMAC plugins are enabled.
  /// With neither, $ALONGSIDE_INSECURE=1 (or true, yes, on) counts as insecure = true.
  std::string security_dir;
  std::string identity;
  bool insecure = false;
};

/// DDS partitions of one Writer or Reader (its own Publisher / Subscriber); empty: the default
/// partition. Under DDS Security the signed permissions say which partitions an identity may
/// publish or subscribe in: Alongside puts the data of, or for, a ship in ship_partition(mmsi).
struct Partitions {
  std::vector<std::string> names;
};

/// Where a sample came from, for audit logs and per-origin checks: the DataWriter that wrote it.
/// Under DDS Security that writer's participant has authenticated with a certificate of the
/// fleet's CA, and its permissions allowed it to publish in the reader's partitions.
struct SampleOrigin {
  /// The writer's GUID as Fast DDS prints it ("<participant prefix>|<entity id>", hex).
  std::string writer_guid;
  /// The writer's DDS source timestamp and this reader's reception timestamp, ns since the Unix
  /// epoch (wall clocks of the two hosts).
  std::int64_t source_timestamp_ns = 0;
  std::int64_t reception_timestamp_ns = 0;
};

/// SampleOrigin of a Fast DDS SampleInfo.
SampleOrigin sample_origin(const eprosima::fastdds::dds::SampleInfo& info);

/// "mmsi.<mmsi>": the partition of a ship's data (reports, state, commands and setpoints for it).
std::string ship_partition(std::uint32_t mmsi);

/// The fault profile ParticipantOptions selects: fault_profile, else ALONGSIDE_FAULT_PROFILE;
/// empty: none.
std::string resolve_fault_profile(const ParticipantOptions& options);

/// Returns the profiles file ParticipantOptions selects: profiles_file, else the environment
/// variable FASTDDS_DEFAULT_PROFILES_FILE, else fallback_profiles_file. Throws DdsError when
/// all are empty.
std::string resolve_profiles_file(const ParticipantOptions& options);

namespace detail {

class ParticipantCore;

/// Shared state of a Writer's or Reader's listener: stats, and a condition variable that is
/// notified on every status change so callers can wait for one without polling.
class StatusWaiter {
 public:
  /// Waits until pred(stats) holds or timeout passes; returns pred(stats) at the end.
  bool wait_for(const std::function<bool(const LinkStats&)>& pred,
                std::chrono::milliseconds timeout);
  /// Wakes the waiters after a change of stats.
  void notify();

  LinkStats stats;

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
};

/// Status callbacks of a DataWriter, counted in a StatusWaiter.
class WriterListener final : public eprosima::fastdds::dds::DataWriterListener {
 public:
  explicit WriterListener(StatusWaiter& status) : status_(status) {}
  void on_publication_matched(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::PublicationMatchedStatus& info) override;
  void on_offered_deadline_missed(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::OfferedDeadlineMissedStatus& status) override;
  void on_offered_incompatible_qos(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& status) override;
  void on_liveliness_lost(eprosima::fastdds::dds::DataWriter* writer,
                          const eprosima::fastdds::dds::LivelinessLostStatus& status) override;

 private:
  StatusWaiter& status_;
};

/// Status callbacks of a DataReader, counted in a StatusWaiter; on_data_available is left to
/// the typed subclass. No exception leaves any callback.
class ReaderListenerBase : public eprosima::fastdds::dds::DataReaderListener {
 public:
  explicit ReaderListenerBase(StatusWaiter& status) : status_(status) {}
  void on_data_available(eprosima::fastdds::dds::DataReader* reader) final;
  void on_subscription_matched(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override;
  void on_requested_deadline_missed(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override;
  void on_requested_incompatible_qos(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader* reader,
                      const eprosima::fastdds::dds::SampleLostStatus& status) override;
  void on_sample_rejected(eprosima::fastdds::dds::DataReader* reader,
                          const eprosima::fastdds::dds::SampleRejectedStatus& status) override;
  void on_liveliness_changed(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::LivelinessChangedStatus& status) override;

 protected:
  /// Takes every available sample; returns how many valid ones were taken. May throw.
  virtual std::uint64_t take_all(eprosima::fastdds::dds::DataReader& reader) = 0;

  StatusWaiter& status_;
};

/// Untyped owner of one DataWriter (created from a profile) and its listener.
class WriterCore {
 public:
  WriterCore(std::shared_ptr<ParticipantCore> participant, const std::string& topic,
             eprosima::fastdds::dds::TypeSupport type, const std::string& profile,
             const Partitions& partitions);
  ~WriterCore();
  WriterCore(const WriterCore&) = delete;
  WriterCore& operator=(const WriterCore&) = delete;

  bool write(void* sample);
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout);
  StatusWaiter& status() { return status_; }
  const std::string& topic() const { return topic_; }

 private:
  std::shared_ptr<ParticipantCore> participant_;
  std::string topic_;
  StatusWaiter status_;
  WriterListener listener_{status_};
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

/// Untyped owner of one DataReader (created from a profile); the listener is owned by the
/// typed Reader and must outlive this object.
class ReaderCore {
 public:
  ReaderCore(std::shared_ptr<ParticipantCore> participant, const std::string& topic,
             eprosima::fastdds::dds::TypeSupport type, const std::string& profile,
             const Partitions& partitions, eprosima::fastdds::dds::DataReaderListener* listener);
  ~ReaderCore();
  ReaderCore(const ReaderCore&) = delete;
  ReaderCore& operator=(const ReaderCore&) = delete;

  const std::string& topic() const { return topic_; }

 private:
  std::shared_ptr<ParticipantCore> participant_;
  std::string topic_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace detail

/// One DomainParticipant created from a participant profile, with one Publisher and one
/// Subscriber (default QoS) for all its Writers and Readers. Constructing it loads the profiles
/// file (resolve_profiles_file()) and throws DdsError naming the file, profile or domain id that
/// failed.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// The domain id the participant joined.
  int domain_id() const;
  /// The profiles file that was loaded.
  const std::string& profiles_file() const;
  /// The active fault profile file; empty if none.
  const std::string& fault_profile() const;
  /// True when DDS Security is on (ParticipantOptions::security_dir).
  bool secure() const;
  /// The identity the participant authenticated as ("" when insecure).
  const std::string& identity() const;
  /// The identity's role (identities/<identity>/role, e.g. "operator"; "" when insecure).
  const std::string& role() const;
  /// Partitions{name} when secure, else the default partition: insecure fleets (labs, tests,
  /// older builds) keep to the default partition, where every endpoint meets every other.
  Partitions partition(const std::string& name) const;
  /// What the fault transport did so far (datagrams, by direction and class); nullopt when no
  /// fault profile is active. Safe from any thread; a process may log it at exit.
  std::optional<FaultCounters> fault_counters() const;

  /// Internal: the shared core that Writers and Readers keep alive.
  const std::shared_ptr<detail::ParticipantCore>& core() const { return core_; }

  /// Registers PubSubType with the participant unless a type of that name already is, and
  /// returns its TypeSupport. Thread-safe; Writer and Reader call it.
  template <typename PubSubType>
  eprosima::fastdds::dds::TypeSupport register_type() {
    return register_type_support(eprosima::fastdds::dds::TypeSupport(new PubSubType()));
  }

 private:
  eprosima::fastdds::dds::TypeSupport register_type_support(
      eprosima::fastdds::dds::TypeSupport type);

  std::shared_ptr<detail::ParticipantCore> core_;
};

/// A DataWriter of T on topic `topic`, with the QoS of the data_writer profile `profile`
/// (e.g. "position_report_writer"). Throws DdsError if the profile does not exist, the topic
/// already exists with another type, or Fast DDS refuses to create it.
template <typename T, typename PubSubType>
class Writer {
 public:
  Writer(Participant& participant, const std::string& topic, const std::string& profile,
         const Partitions& partitions = {})
      : core_(participant.core(), topic, participant.register_type<PubSubType>(), profile,
              partitions) {}

  /// Publishes one sample; false if Fast DDS refused it (a reliable writer whose history is
  /// full past its blocking time, say).
  [[nodiscard]] bool write(const T& sample) { return core_.write(const_cast<T*>(&sample)); }

  /// Waits until every matched reliable reader has acknowledged every sample written so far,
  /// or timeout passes; true if they have (always true for a BEST_EFFORT writer).
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    return core_.wait_for_acknowledgments(timeout);
  }

  /// Waits until at least `count` readers are matched or timeout passes; true if they are.
  bool wait_for_match(std::chrono::milliseconds timeout, int count = 1) {
    return wait_for([count](const LinkStats& s) { return s.matched.load() >= count; }, timeout);
  }

  /// Waits until pred(stats()) holds or timeout passes (woken by every status change).
  bool wait_for(const std::function<bool(const LinkStats&)>& pred,
                std::chrono::milliseconds timeout) {
    return core_.status().wait_for(pred, timeout);
  }

  const LinkStats& stats() { return core_.status().stats; }
  const std::string& topic() const { return core_.topic(); }

 private:
  detail::WriterCore core_;
};

/// A DataReader of T on topic `topic`, with the QoS of the data_reader profile `profile`
/// (e.g. "position_report_reader"). Either queues samples (take()) or hands each to a callback.
/// Throws DdsError like Writer.
template <typename T, typename PubSubType>
class Reader {
 public:
  using Callback = std::function<void(const T&)>;
  /// A callback that is also told where the sample came from.
  using OriginCallback = std::function<void(const T&, const SampleOrigin&)>;

  /// Queue mode: keeps up to queue_capacity samples (at least 1); when full the oldest is
  /// dropped and counted in stats().queue_dropped.
  Reader(Participant& participant, const std::string& topic, const std::string& profile,
         std::size_t queue_capacity = 64)
      : Reader(participant, topic, profile, Partitions{}, queue_capacity) {}
  /// Queue mode in `partitions`.
  Reader(Participant& participant, const std::string& topic, const std::string& profile,
         const Partitions& partitions, std::size_t queue_capacity = 64)
      : listener_(status_, queue_capacity == 0 ? 1 : queue_capacity, nullptr),
        core_(participant.core(), topic, participant.register_type<PubSubType>(), profile,
              partitions, &listener_) {}

  /// Callback mode: callback(sample) runs on the Fast DDS listener thread for each valid
  /// sample; an exception it throws is caught and counted in stats().listener_errors.
  Reader(Participant& participant, const std::string& topic, const std::string& profile,
         Callback callback)
      : Reader(participant, topic, profile, Partitions{}, std::move(callback)) {}
  /// Callback mode in `partitions`.
  Reader(Participant& participant, const std::string& topic, const std::string& profile,
         const Partitions& partitions, Callback callback)
      : listener_(status_, 1, std::move(callback)),
        core_(participant.core(), topic, participant.register_type<PubSubType>(), profile,
              partitions, &listener_) {}

  /// Callback mode with the sample's origin, in `partitions`.
  Reader(Participant& participant, const std::string& topic, const std::string& profile,
         const Partitions& partitions, OriginCallback callback)
      : listener_(status_, 1, nullptr, std::move(callback)),
        core_(participant.core(), topic, participant.register_type<PubSubType>(), profile,
              partitions, &listener_) {}

  /// Removes and returns the oldest queued sample, waiting up to timeout for one; nullopt if
  /// none came (or in callback mode).
  std::optional<T> take(std::chrono::milliseconds timeout) { return listener_.pop(timeout); }
  /// take() without waiting.
  std::optional<T> try_take() { return listener_.pop(std::chrono::milliseconds(0)); }
  /// Samples waiting in the queue.
  std::size_t queued() { return listener_.size(); }

  /// Waits until at least `count` writers are matched or timeout passes; true if they are.
  bool wait_for_match(std::chrono::milliseconds timeout, int count = 1) {
    return wait_for([count](const LinkStats& s) { return s.matched.load() >= count; }, timeout);
  }

  /// Waits until pred(stats()) holds or timeout passes (woken by every status change and
  /// every sample).
  bool wait_for(const std::function<bool(const LinkStats&)>& pred,
                std::chrono::milliseconds timeout) {
    return status_.wait_for(pred, timeout);
  }

  const LinkStats& stats() { return status_.stats; }
  const std::string& topic() const { return core_.topic(); }

 private:
  /// Takes samples into the queue or hands them to the callback.
  class Listener final : public detail::ReaderListenerBase {
   public:
    Listener(detail::StatusWaiter& status, std::size_t capacity, Callback callback,
             OriginCallback origin_callback = nullptr)
        : ReaderListenerBase(status),
          capacity_(capacity),
          callback_(std::move(callback)),
          origin_callback_(std::move(origin_callback)) {}

    std::optional<T> pop(std::chrono::milliseconds timeout) {
      std::unique_lock<std::mutex> lock(mutex_);
      if (!ready_.wait_for(lock, timeout, [this] { return !queue_.empty(); })) {
        return std::nullopt;
      }
      std::optional<T> out(std::move(queue_.front()));
      queue_.pop_front();
      return out;
    }

    std::size_t size() {
      std::lock_guard<std::mutex> lock(mutex_);
      return queue_.size();
    }

   protected:
    std::uint64_t take_all(eprosima::fastdds::dds::DataReader& reader) override {
      std::uint64_t taken = 0;
      T sample;
      eprosima::fastdds::dds::SampleInfo info;
      while (reader.take_next_sample(&sample, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;  // disposed / unregistered instance notifications
        ++taken;
        if (origin_callback_) {
          origin_callback_(sample, sample_origin(info));
          continue;
        }
        if (callback_) {
          callback_(sample);
          continue;
        }
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (queue_.size() >= capacity_) {
            queue_.pop_front();
            status_.stats.queue_dropped.fetch_add(1);
          }
          queue_.push_back(sample);
        }
        ready_.notify_one();
      }
      return taken;
    }

   private:
    const std::size_t capacity_;
    const Callback callback_;
    const OriginCallback origin_callback_;
    std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<T> queue_;
  };

  // Declaration order matters: the listener outlives the DataReader (core_ is destroyed first).
  detail::StatusWaiter status_;
  Listener listener_;
  detail::ReaderCore core_;
};

}  // namespace alongside::dds
