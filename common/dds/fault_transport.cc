#include "common/dds/fault_transport.h"

#include <fastdds/rtps/network/SenderResource.h>
#include <fastdds/rtps/transport/TransportReceiverInterface.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>
#include <sstream>
#include <utility>

namespace alongside::dds {

namespace rtps = eprosima::fastrtps::rtps;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::size_t kRtpsHeaderSize = 20;
constexpr std::uint8_t kBuiltinKindMask = 0xC0;
/// How long the delay thread may block in one low-level send.
constexpr std::chrono::milliseconds kDelayedSendTimeout{100};

std::uint32_t read_entity_id(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

bool is_user_entity(std::uint32_t id) {
  return id != 0 && (static_cast<std::uint8_t>(id & 0xFFU) & kBuiltinKindMask) != kBuiltinKindMask;
}

/// FNV-1a over the datagram, skipping vendor submessages (id >= 0x80): tells a new datagram
/// from the same one sent on another sender resource. Debian's Fast DDS build rewrites its
/// statistics submessage (0x80) inside the low-level UDP send, once per destination, so the
/// bytes of a datagram change between the calls for one message.
std::uint64_t fingerprint(const std::uint8_t* data, std::size_t size) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto mix = [&h](const std::uint8_t* p, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ULL;
    }
  };
  if (size < kRtpsHeaderSize) {
    mix(data, size);
    return h;
  }
  mix(data, kRtpsHeaderSize);
  std::size_t pos = kRtpsHeaderSize;
  while (pos + 4 <= size) {
    const bool little = (data[pos + 1] & 0x01U) != 0;
    std::size_t length = little ? std::size_t{data[pos + 2]} | (std::size_t{data[pos + 3]} << 8)
                                : (std::size_t{data[pos + 2]} << 8) | std::size_t{data[pos + 3]};
    const bool to_end = length == 0 && data[pos] != 0x01 && data[pos] != 0x09;  // PAD, INFO_TS
    if (to_end || pos + 4 + length > size) length = size - pos - 4;
    if (data[pos] < 0x80) mix(data + pos, 4 + length);
    pos += 4 + length;
  }
  return h;
}

/// The decision of the datagram this thread is sending through several sender resources.
struct SendMemo {
  const FaultInjector* owner = nullptr;
  const std::uint8_t* buffer = nullptr;
  std::uint32_t size = 0;
  std::uint64_t hash = 0;
  std::vector<const rtps::SenderResource*> used;
  FaultDecision decision;
};
thread_local SendMemo t_memo;

/// LocatorsIterator over a vector of locators (the delay queue keeps copies). Fast DDS's
/// interface has a non-virtual destructor; these objects live on the stack only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
class VectorLocatorsIterator final : public rtps::LocatorsIterator {
 public:
  explicit VectorLocatorsIterator(std::vector<rtps::Locator_t>::const_iterator it) : it_(it) {}
  LocatorsIterator& operator++() override {
    ++it_;
    return *this;
  }
  bool operator==(const LocatorsIterator& other) const override {
    return it_ == static_cast<const VectorLocatorsIterator&>(other).it_;
  }
  bool operator!=(const LocatorsIterator& other) const override { return !(*this == other); }
  const rtps::Locator_t& operator*() const override { return *it_; }

 private:
  std::vector<rtps::Locator_t>::const_iterator it_;
};
#pragma GCC diagnostic pop

void append(std::ostringstream& out, const char* name, const FaultClassCounters& c) {
  out << name << " seen=" << c.seen << " dropped=" << c.dropped << " blacked_out=" << c.blacked_out
      << " delayed=" << c.delayed << " duplicated=" << c.duplicated << " reordered=" << c.reordered
      << " discarded_at_stop=" << c.discarded_at_stop;
}

}  // namespace

std::string FaultCounters::to_string() const {
  std::ostringstream out;
  append(out, "sent_user", sent_user);
  out << "; ";
  append(out, "sent_discovery", sent_discovery);
  out << "; ";
  append(out, "received_user", received_user);
  out << "; ";
  append(out, "received_discovery", received_discovery);
  return out.str();
}

RtpsSummary classify_rtps(const std::uint8_t* data, std::size_t size) {
  RtpsSummary s;
  if (data == nullptr || size < kRtpsHeaderSize || std::memcmp(data, "RTPS", 4) != 0) return s;
  s.rtps = true;
  std::size_t pos = kRtpsHeaderSize;
  bool user = false;
  while (pos + 4 <= size) {
    const std::uint8_t id = data[pos];
    const std::uint8_t flags = data[pos + 1];
    std::size_t length = (flags & 0x01U) != 0
                             ? std::size_t{data[pos + 2]} | (std::size_t{data[pos + 3]} << 8)
                             : (std::size_t{data[pos + 2]} << 8) | std::size_t{data[pos + 3]};
    const std::size_t body = pos + 4;
    if (length == 0 && id != 0x01 && id != 0x09) length = size - body;  // to the end
    const std::uint8_t* b = data + body;
    const std::size_t avail = size - body;
    std::uint32_t reader = 0;
    std::uint32_t writer = 0;
    bool named = false;
    bool reader_side = false;
    switch (id) {
      case 0x06:  // ACKNACK
      case 0x12:  // NACK_FRAG
        reader_side = true;
        [[fallthrough]];
      case 0x07:  // HEARTBEAT
      case 0x08:  // GAP
      case 0x13:  // HEARTBEAT_FRAG
        if (avail >= 8) {
          reader = read_entity_id(b);
          writer = read_entity_id(b + 4);
          named = true;
        }
        break;
      case 0x15:  // DATA
      case 0x16:  // DATA_FRAG
        if (avail >= 12) {
          reader = read_entity_id(b + 4);
          writer = read_entity_id(b + 8);
          named = true;
        }
        break;
      default:  // INFO_*, PAD, vendor (0x80 statistics), ...: no endpoint
        break;
    }
    if (named) {
      user = user || is_user_entity(reader) || is_user_entity(writer);
      const std::uint32_t sender = reader_side ? reader : writer;
      if (sender != 0) s.sender_entity_ids.push_back(sender);
    }
    if (length > avail) break;
    pos = body + length;
  }
  s.traffic = user ? TrafficClass::kUserData : TrafficClass::kDiscovery;
  return s;
}

// ---- FaultInjector -------------------------------------------------------------------------

FaultClassCounters FaultInjector::AtomicCounters::load() const {
  return {seen.load(),       dropped.load(),   blacked_out.load(),      delayed.load(),
          duplicated.load(), reordered.load(), discarded_at_stop.load()};
}

FaultInjector::FaultInjector(FaultEngineConfig config, Clock::time_point epoch, std::string name)
    : epoch_(epoch), name_(std::move(name)), engine_(std::move(config)) {
  worker_ = std::thread([this] { serve(); });
}

FaultInjector::~FaultInjector() { stop(); }

void FaultInjector::register_endpoint(std::uint32_t entity_id, const std::string& topic) {
  std::lock_guard<std::mutex> lock(topics_mutex_);
  topics_[entity_id] = topic;
}

FaultInjector::AtomicCounters& FaultInjector::counters_for(FaultDirection direction,
                                                           TrafficClass traffic) {
  const bool user = traffic == TrafficClass::kUserData;
  if (direction == FaultDirection::kSend) return user ? sent_user_ : sent_discovery_;
  return user ? received_user_ : received_discovery_;
}

FaultCounters FaultInjector::counters() const {
  return {sent_user_.load(), sent_discovery_.load(), received_user_.load(),
          received_discovery_.load()};
}

FaultDecision FaultInjector::decide(FaultDirection direction, const RtpsSummary& summary) {
  FaultMessage message;
  message.direction = direction;
  message.traffic = summary.traffic;
  if (direction == FaultDirection::kSend) {
    std::lock_guard<std::mutex> lock(topics_mutex_);
    for (std::uint32_t id : summary.sender_entity_ids) {
      if (auto it = topics_.find(id); it != topics_.end()) message.topics.push_back(it->second);
    }
  }
  message.t_s = std::chrono::duration<double>(Clock::now() - epoch_).count();
  std::lock_guard<std::mutex> lock(engine_mutex_);
  return engine_.decide(message);
}

void FaultInjector::count(AtomicCounters& c, const FaultDecision& d) {
  c.seen.fetch_add(1);
  if (d.blacked_out) c.blacked_out.fetch_add(1);
  if (d.dropped) c.dropped.fetch_add(1);
  if (d.delay.count() > 0) c.delayed.fetch_add(1);
  if (d.duplicated) c.duplicated.fetch_add(1);
  if (d.reordered) c.reordered.fetch_add(1);
}

bool FaultInjector::send(rtps::SenderResource* low, const rtps::octet* buffer, std::uint32_t size,
                         rtps::LocatorsIterator* begin, rtps::LocatorsIterator* end,
                         const Clock::time_point& timeout) {
  if (stopped_.load()) return low->send(buffer, size, begin, end, timeout);
  SendMemo& memo = t_memo;
  const std::uint64_t hash = fingerprint(buffer, size);
  const bool same = memo.owner == this && memo.buffer == buffer && memo.size == size &&
                    memo.hash == hash &&
                    std::find(memo.used.begin(), memo.used.end(), low) == memo.used.end();
  if (same) {
    memo.used.push_back(low);
  } else {
    const RtpsSummary summary = classify_rtps(buffer, size);
    const FaultDecision d = decide(FaultDirection::kSend, summary);
    count(counters_for(FaultDirection::kSend, summary.traffic), d);
    memo = SendMemo{this, buffer, size, hash, {low}, d};
  }
  const FaultDecision& d = memo.decision;
  if (d.dropped || d.blacked_out) return true;
  if (d.delay.count() == 0 && !d.duplicated) return low->send(buffer, size, begin, end, timeout);

  std::vector<rtps::Locator_t> destinations;
  for (; *begin != *end; ++(*begin)) destinations.push_back(**begin);
  const int copies = d.duplicated ? 2 : 1;
  if (d.delay.count() == 0) {
    bool ok = true;
    for (int i = 0; i < copies; ++i) {
      VectorLocatorsIterator b(destinations.cbegin());
      VectorLocatorsIterator e(destinations.cend());
      ok = low->send(buffer, size, &b, &e, timeout) && ok;
    }
    return ok;
  }
  const Clock::time_point due = Clock::now() + d.delay;
  for (int i = 0; i < copies; ++i) {
    Job job;
    job.bytes.assign(buffer, buffer + size);
    job.sender = low;
    job.destinations = destinations;
    enqueue(due, std::move(job));
  }
  return true;
}

void FaultInjector::receive(eprosima::fastdds::rtps::TransportReceiverInterface* next,
                            const rtps::octet* buffer, std::uint32_t size,
                            const rtps::Locator_t& local, const rtps::Locator_t& remote) {
  if (stopped_.load()) {
    next->OnDataReceived(buffer, size, local, remote);
    return;
  }
  const RtpsSummary summary = classify_rtps(buffer, size);
  const FaultDecision d = decide(FaultDirection::kReceive, summary);
  count(counters_for(FaultDirection::kReceive, summary.traffic), d);
  if (d.dropped || d.blacked_out) return;
  const int copies = d.duplicated ? 2 : 1;
  if (d.delay.count() == 0) {
    for (int i = 0; i < copies; ++i) next->OnDataReceived(buffer, size, local, remote);
    return;
  }
  const Clock::time_point due = Clock::now() + d.delay;
  for (int i = 0; i < copies; ++i) {
    Job job;
    job.bytes.assign(buffer, buffer + size);
    job.receiver = next;
    job.local = local;
    job.remote = remote;
    enqueue(due, std::move(job));
  }
}

void FaultInjector::enqueue(Clock::time_point due, Job job) {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (stopping_) return;  // racing stop(): the datagram is lost with the transport
    queue_.emplace(Due{due, next_order_++}, std::move(job));
  }
  queue_changed_.notify_one();
}

void FaultInjector::run(Job& job) {
  const auto size = static_cast<std::uint32_t>(job.bytes.size());
  if (job.sender != nullptr) {
    VectorLocatorsIterator b(job.destinations.cbegin());
    VectorLocatorsIterator e(job.destinations.cend());
    (void)job.sender->send(job.bytes.data(), size, &b, &e, Clock::now() + kDelayedSendTimeout);
  } else if (job.receiver != nullptr) {
    job.receiver->OnDataReceived(job.bytes.data(), size, job.local, job.remote);
  }
}

void FaultInjector::serve() {
  std::unique_lock<std::mutex> lock(queue_mutex_);
  while (!stopping_) {
    if (queue_.empty()) {
      queue_changed_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      continue;
    }
    const Clock::time_point due = queue_.begin()->first.first;
    if (Clock::now() < due) {
      queue_changed_.wait_until(lock, due);
      continue;
    }
    auto node = queue_.extract(queue_.begin());
    lock.unlock();
    try {
      run(node.mapped());
    } catch (...) {  // a Fast DDS call that throws must not end the thread
    }
    lock.lock();
  }
}

void FaultInjector::stop() {
  std::call_once(stop_once_, [this] {
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      stopping_ = true;
    }
    queue_changed_.notify_all();
    if (worker_.joinable()) worker_.join();
    std::map<Due, Job> left;
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      left.swap(queue_);
    }
    for (const auto& [due, job] : left) {
      const RtpsSummary s = classify_rtps(job.bytes.data(), job.bytes.size());
      counters_for(job.sender != nullptr ? FaultDirection::kSend : FaultDirection::kReceive,
                   s.traffic)
          .discarded_at_stop.fetch_add(1);
    }
    stopped_.store(true);
    spdlog::info("fault injection stopped ({}): {}", name_, counters().to_string());
  });
}

// ---- FaultTransportDescriptor / FaultTransport ----------------------------------------------

FaultTransportDescriptor::FaultTransportDescriptor(std::shared_ptr<FaultInjector> injector)
    : ChainingTransportDescriptor(
          std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>()),
      injector_(std::move(injector)) {}

eprosima::fastdds::rtps::TransportInterface* FaultTransportDescriptor::create_transport() const {
  return new FaultTransport(*this);
}

FaultTransport::FaultTransport(const FaultTransportDescriptor& descriptor)
    : ChainingTransport(descriptor), descriptor_(descriptor) {}

FaultTransport::~FaultTransport() { descriptor_.injector()->stop(); }

bool FaultTransport::send(rtps::SenderResource* low_sender_resource, const rtps::octet* send_buffer,
                          uint32_t send_buffer_size,
                          rtps::LocatorsIterator* destination_locators_begin,
                          rtps::LocatorsIterator* destination_locators_end,
                          const Clock::time_point& timeout) {
  return descriptor_.injector()->send(low_sender_resource, send_buffer, send_buffer_size,
                                      destination_locators_begin, destination_locators_end,
                                      timeout);
}

void FaultTransport::receive(eprosima::fastdds::rtps::TransportReceiverInterface* next_receiver,
                             const rtps::octet* receive_buffer, uint32_t receive_buffer_size,
                             const rtps::Locator_t& local_locator,
                             const rtps::Locator_t& remote_locator) {
  descriptor_.injector()->receive(next_receiver, receive_buffer, receive_buffer_size, local_locator,
                                  remote_locator);
}

void FaultTransport::shutdown() {
  descriptor_.injector()->stop();
  low_level_transport_->shutdown();
}

}  // namespace alongside::dds
