#pragma once
// alongside::dds fault models: the per-message decisions of the fault transport
// (fault_transport.h) on plain structs, with no DDS or Protobuf in sight, so they can be
// unit-tested alone. One FaultEngine per process participant; the transport asks it once per
// datagram ("message" below) and carries the decision out.
//
// Loss models:
//   Bernoulli:        each message is lost with probability p, independently.
//   Gilbert-Elliott:  a two-state Markov chain, good (G) and bad (B); a message is lost with
//                     probability loss_in_good in G and loss_in_bad in B. Discrete form: the
//                     chain steps once per message, P(G->B) = p_good_to_bad, P(B->G) =
//                     p_bad_to_good; stationary pi_B = p_gb / (p_gb + p_bg); long-run loss
//                     L = (1 - pi_B) k + pi_B h (k = loss_in_good, h = loss_in_bad); with h = 1,
//                     k = 0 the mean loss burst is 1 / p_bg messages. Continuous form: rates
//                     r_gb, r_bg (1/s); between two messages dt s apart the chain moves with
//                     P(B at t+dt | B at t) = pi_B + (1 - pi_B) e^{-(r_gb + r_bg) dt},
//                     P(B at t+dt | G at t) = pi_B (1 - e^{-(r_gb + r_bg) dt}); mean time in B
//                     is 1 / r_bg s.

#include <chrono>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace alongside::dds {

/// The generator every decision draws from (deterministic for a given seed).
using FaultRng = std::mt19937_64;

/// Parameters of a Gilbert-Elliott chain (see the header comment).
struct GilbertElliottParams {
  /// Discrete chain: probability per message of G->B and B->G, [0, 1]. Unused if continuous.
  double p_good_to_bad = 0.0;
  double p_bad_to_good = 1.0;
  /// Continuous chain: rates of G->B and B->G, 1/s. Used if continuous.
  bool continuous = false;
  double rate_good_to_bad_per_s = 0.0;
  double rate_bad_to_good_per_s = 1.0;
  /// Loss probability in G and in B, [0, 1].
  double loss_in_good = 0.0;
  double loss_in_bad = 1.0;

  /// Stationary probability of the bad state, [0, 1].
  double stationary_bad() const;
  /// Long-run loss fraction, [0, 1].
  double stationary_loss() const;
};

/// A discrete chain with long-run loss `loss_rate` and mean bad-state run `mean_burst_messages`
/// (>= 1) messages. nullopt if no such chain exists (p_good_to_bad would exceed 1, or loss_rate
/// outside [loss_in_good, loss_in_bad)).
std::optional<GilbertElliottParams> gilbert_elliott_from_burst_messages(double loss_rate,
                                                                        double mean_burst_messages,
                                                                        double loss_in_good,
                                                                        double loss_in_bad);
/// A continuous chain with long-run loss `loss_rate` and mean time in the bad state
/// `mean_burst_s` (> 0) s. nullopt if loss_rate is outside [loss_in_good, loss_in_bad).
std::optional<GilbertElliottParams> gilbert_elliott_from_burst_seconds(double loss_rate,
                                                                       double mean_burst_s,
                                                                       double loss_in_good,
                                                                       double loss_in_bad);

/// Gilbert-Elliott loss process; starts in the good state.
class GilbertElliottLoss {
 public:
  explicit GilbertElliottLoss(const GilbertElliottParams& params) : params_(params) {}
  /// Steps the chain to time t_s (s, continuous form; ignored by the discrete form) and
  /// returns true if the message is lost.
  bool lose(FaultRng& rng, double t_s);
  /// Whether the chain is in the bad state now.
  bool bad() const { return bad_; }
  const GilbertElliottParams& params() const { return params_; }

 private:
  GilbertElliottParams params_;
  bool bad_ = false;
  std::optional<double> last_t_s_;
};

/// How a rule's jitter is drawn.
enum class JitterShape { kUniform, kNormal };

/// Which way a rule acts.
enum class FaultDirection { kSend, kReceive, kBoth };

/// Whether a datagram is discovery/liveliness (builtin entities) or user data.
enum class TrafficClass { kDiscovery, kUserData };

/// A blackout window, s, relative to the engine's epoch: [start_s, start_s + duration_s).
struct BlackoutWindow {
  double start_s = 0.0;
  double duration_s = 0.0;
};

/// One rule on plain values (built from a validated FaultRule by fault_profile.h).
struct FaultRuleSpec {
  std::string name;
  FaultDirection direction = FaultDirection::kSend;
  /// Topic names; empty: all. Send direction only.
  std::vector<std::string> topics;
  std::optional<double> bernoulli_p;  ///< [0, 1]
  std::optional<GilbertElliottParams> gilbert_elliott;
  double delay_ms = 0.0;   ///< ms, >= 0
  double jitter_ms = 0.0;  ///< ms, >= 0 (bound)
  JitterShape jitter_shape = JitterShape::kUniform;
  double duplicate_p = 0.0;        ///< [0, 1]
  double reorder_p = 0.0;          ///< [0, 1]
  double reorder_window_ms = 0.0;  ///< ms, >= 0
  std::vector<BlackoutWindow> blackouts;
};

/// Everything a process's engine needs.
struct FaultEngineConfig {
  std::uint64_t seed = 0;
  bool include_discovery = false;
  std::vector<FaultRuleSpec> rules;
};

/// What to do with one message.
struct FaultDecision {
  bool dropped = false;               ///< lost (loss model); not sent/delivered
  bool blacked_out = false;           ///< dropped by a blackout window
  std::chrono::nanoseconds delay{0};  ///< hold before sending/delivering, >= 0
  bool duplicated = false;            ///< send/deliver twice
  bool reordered = false;             ///< held back by a reorder window
  bool matched = false;               ///< some rule applied to the message
};

/// A message as the engine sees it.
struct FaultMessage {
  FaultDirection direction = FaultDirection::kSend;  ///< kSend or kReceive
  TrafficClass traffic = TrafficClass::kUserData;
  /// Topics of the local endpoints named in the datagram (send direction; may be empty).
  std::vector<std::string> topics;
  /// Time since the engine's epoch, s (negative before the epoch).
  double t_s = 0.0;
};

/// The rules of one process: not thread-safe (the transport serializes calls).
class FaultEngine {
 public:
  explicit FaultEngine(FaultEngineConfig config);
  /// Decides the fate of one message; draws from the engine's generator in a fixed order
  /// (rule by rule: loss, jitter, duplicate, reorder), so a seed replays exactly.
  FaultDecision decide(const FaultMessage& message);
  const FaultEngineConfig& config() const { return config_; }

 private:
  struct RuleState {
    std::optional<GilbertElliottLoss> gilbert_elliott;
  };
  bool matches(const FaultRuleSpec& rule, const FaultMessage& message) const;

  FaultEngineConfig config_;
  std::vector<RuleState> states_;
  FaultRng rng_;
};

}  // namespace alongside::dds
