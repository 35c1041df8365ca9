#pragma once
// alongside::dds fault transport: a Fast DDS 2.9 ChainingTransport over UDPv4 that drops,
// delays, jitters, duplicates and reorders RTPS datagrams as a process's fault profile says
// (fault_profile.h, fault_model.h; docs/fault_injection.md). dds::Participant installs it as
// the participant's only transport when a profile is active; it can also be used directly:
//
//   auto injector = std::make_shared<FaultInjector>(engine_config(profile), epoch, "leader");
//   qos.transport().use_builtin_transports = false;
//   qos.transport().user_transports.push_back(
//       std::make_shared<FaultTransportDescriptor>(injector));
//
// Classification (discovery vs user data). Each datagram is walked submessage by submessage
// after its 20-byte RTPS header; the submessages that name endpoints (ACKNACK 0x06,
// HEARTBEAT 0x07, GAP 0x08, NACK_FRAG 0x12, HEARTBEAT_FRAG 0x13: readerId, writerId at body
// offset 0 and 4; DATA 0x15, DATA_FRAG 0x16: at offset 4 and 8) give entity ids. A datagram is
// user data if any non-zero id has a user entity kind (kind & 0xC0 != 0xC0); otherwise it is
// discovery (SPDP/SEDP/WLP: builtin entities, kind & 0xC0 == 0xC0), as is anything that is
// not RTPS. Unknown submessages (Debian's statistics vendor submessage 0x80) are skipped.
// Entity kinds were chosen over ports because they hold for every port mapping, initial peer
// and unicast/multicast choice, on both the send and the receive side, and because they also
// give the local writer/reader a datagram belongs to (topic selection on send).
//
// One decision per datagram. Fast DDS calls send() once per low-level sender resource (two on
// a host with one interface besides loopback) with the same buffer; the decision of the first
// call is reused for the next calls with the same buffer, size and content from the same
// thread (as long as that sender resource has not been used yet), so counts, loss runs and
// Gilbert-Elliott steps are per datagram, not per call.
//
// Delays. A delayed (or reordered) datagram is copied, with its destination locators, into a
// queue served by one thread the FaultInjector owns; a delayed received datagram is handed to
// the next receiver from that thread. stop() (called by the transport's shutdown(), which Fast
// DDS calls before it releases its sender and receiver resources, and by dds::Participant
// before it deletes the participant) joins the thread and discards what is still queued;
// afterwards all traffic passes untouched.
//
// Threads: send() and receive() run on Fast DDS threads; the engine is serialized by a mutex;
// counters are atomics readable at any time from any thread.

#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/fault_model.h"

namespace alongside::dds {

/// What the transport did to one traffic class in one direction. Counts are of datagrams
/// (RTPS messages), not of DDS samples: a datagram may carry several samples or none.
struct FaultClassCounters {
  std::uint64_t seen = 0;               ///< datagrams of this class and direction
  std::uint64_t dropped = 0;            ///< lost by a loss model
  std::uint64_t blacked_out = 0;        ///< dropped inside a blackout window
  std::uint64_t delayed = 0;            ///< held in the delay queue (delay, jitter or reorder)
  std::uint64_t duplicated = 0;         ///< sent/delivered twice
  std::uint64_t reordered = 0;          ///< held back by a reorder window
  std::uint64_t discarded_at_stop = 0;  ///< still queued when the transport stopped
};

/// All counters of one FaultInjector.
struct FaultCounters {
  FaultClassCounters sent_user;
  FaultClassCounters sent_discovery;
  FaultClassCounters received_user;
  FaultClassCounters received_discovery;
  /// "sent_user seen=.. dropped=.. ...; sent_discovery ...; ..." for logs.
  std::string to_string() const;
};

/// The class of an RTPS datagram and the entity ids of the endpoints that sent it.
struct RtpsSummary {
  TrafficClass traffic = TrafficClass::kDiscovery;
  bool rtps = false;  ///< starts with a valid RTPS header
  /// Entity ids (big-endian key + kind) of the sending side's endpoints: writerId of DATA,
  /// DATA_FRAG, HEARTBEAT, HEARTBEAT_FRAG and GAP; readerId of ACKNACK and NACK_FRAG.
  std::vector<std::uint32_t> sender_entity_ids;
};

/// Classifies one datagram (header comment). Never reads past `size`.
RtpsSummary classify_rtps(const std::uint8_t* data, std::size_t size);

/// The entity id of a Fast DDS EntityId_t's four octets, as classify_rtps() reports it.
inline std::uint32_t entity_id_value(const std::uint8_t (&value)[4]) {
  return (std::uint32_t{value[0]} << 24) | (std::uint32_t{value[1]} << 16) |
         (std::uint32_t{value[2]} << 8) | std::uint32_t{value[3]};
}

/// The per-participant fault state shared by the transport descriptor, the transport Fast DDS
/// creates from it, and the dds::Participant: engine, counters, delay queue and its thread.
class FaultInjector {
 public:
  /// @param epoch the instant blackouts are relative to (steady clock).
  /// @param name for the teardown log line (e.g. "domain 7 profile loss30.pbtxt").
  FaultInjector(FaultEngineConfig config, std::chrono::steady_clock::time_point epoch,
                std::string name);
  ~FaultInjector();
  FaultInjector(const FaultInjector&) = delete;
  FaultInjector& operator=(const FaultInjector&) = delete;

  /// Maps a local writer's or reader's entity id to its topic (for FaultRuleSpec::topics).
  void register_endpoint(std::uint32_t entity_id, const std::string& topic);

  /// ChainingTransport::send(): applies the rules, then sends through `low` now, later (delay
  /// queue) or not at all. Returns what Fast DDS expects (true also for a dropped datagram).
  bool send(eprosima::fastrtps::rtps::SenderResource* low,
            const eprosima::fastrtps::rtps::octet* buffer, std::uint32_t size,
            eprosima::fastrtps::rtps::LocatorsIterator* begin,
            eprosima::fastrtps::rtps::LocatorsIterator* end,
            const std::chrono::steady_clock::time_point& timeout);

  /// ChainingTransport::receive(): applies the rules, then hands the datagram to `next` now,
  /// later or not at all.
  void receive(eprosima::fastdds::rtps::TransportReceiverInterface* next,
               const eprosima::fastrtps::rtps::octet* buffer, std::uint32_t size,
               const eprosima::fastrtps::rtps::Locator_t& local,
               const eprosima::fastrtps::rtps::Locator_t& remote);

  /// Joins the delay thread, discards queued datagrams (counted), logs the counters (spdlog,
  /// once); later traffic passes untouched. Idempotent, thread-safe.
  void stop();

  /// A snapshot of the counters.
  FaultCounters counters() const;
  /// The instant blackouts are relative to.
  std::chrono::steady_clock::time_point epoch() const { return epoch_; }

 private:
  struct AtomicCounters {
    std::atomic<std::uint64_t> seen{0}, dropped{0}, blacked_out{0}, delayed{0}, duplicated{0},
        reordered{0}, discarded_at_stop{0};
    FaultClassCounters load() const;
  };
  struct Job {
    std::vector<eprosima::fastrtps::rtps::octet> bytes;
    eprosima::fastrtps::rtps::SenderResource* sender = nullptr;  // send job
    std::vector<eprosima::fastrtps::rtps::Locator_t> destinations;
    eprosima::fastdds::rtps::TransportReceiverInterface* receiver = nullptr;  // receive job
    eprosima::fastrtps::rtps::Locator_t local, remote;
  };
  using Due = std::pair<std::chrono::steady_clock::time_point, std::uint64_t>;

  AtomicCounters& counters_for(FaultDirection direction, TrafficClass traffic);
  FaultDecision decide(FaultDirection direction, const RtpsSummary& summary);
  void count(AtomicCounters& c, const FaultDecision& d);
  void enqueue(std::chrono::steady_clock::time_point due, Job job);
  static void run(Job& job);
  void serve();

  const std::chrono::steady_clock::time_point epoch_;
  const std::string name_;
  std::mutex engine_mutex_;
  FaultEngine engine_;
  mutable std::mutex topics_mutex_;
  std::map<std::uint32_t, std::string> topics_;
  AtomicCounters sent_user_, sent_discovery_, received_user_, received_discovery_;

  std::atomic<bool> stopped_{false};
  std::mutex queue_mutex_;
  std::condition_variable queue_changed_;
  std::map<Due, Job> queue_;
  std::uint64_t next_order_ = 0;
  bool stopping_ = false;
  std::once_flag stop_once_;
  std::thread worker_;
};

/// Descriptor of the fault transport over a default UDPv4 transport (the low level).
class FaultTransportDescriptor : public eprosima::fastdds::rtps::ChainingTransportDescriptor {
 public:
  explicit FaultTransportDescriptor(std::shared_ptr<FaultInjector> injector);
  eprosima::fastdds::rtps::TransportInterface* create_transport() const override;
  const std::shared_ptr<FaultInjector>& injector() const { return injector_; }

 private:
  std::shared_ptr<FaultInjector> injector_;
};

/// The transport Fast DDS creates from FaultTransportDescriptor; forwards to its injector.
class FaultTransport : public eprosima::fastdds::rtps::ChainingTransport {
 public:
  explicit FaultTransport(const FaultTransportDescriptor& descriptor);
  ~FaultTransport() override;

  eprosima::fastdds::rtps::TransportDescriptorInterface* get_configuration() override {
    return &descriptor_;
  }
  bool send(eprosima::fastrtps::rtps::SenderResource* low_sender_resource,
            const eprosima::fastrtps::rtps::octet* send_buffer, uint32_t send_buffer_size,
            eprosima::fastrtps::rtps::LocatorsIterator* destination_locators_begin,
            eprosima::fastrtps::rtps::LocatorsIterator* destination_locators_end,
            const std::chrono::steady_clock::time_point& timeout) override;
  void receive(eprosima::fastdds::rtps::TransportReceiverInterface* next_receiver,
               const eprosima::fastrtps::rtps::octet* receive_buffer, uint32_t receive_buffer_size,
               const eprosima::fastrtps::rtps::Locator_t& local_locator,
               const eprosima::fastrtps::rtps::Locator_t& remote_locator) override;
  void shutdown() override;

 private:
  FaultTransportDescriptor descriptor_;
};

}  // namespace alongside::dds
