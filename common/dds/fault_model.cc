#include "common/dds/fault_model.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace alongside::dds {

double GilbertElliottParams::stationary_bad() const {
  const double to_bad = continuous ? rate_good_to_bad_per_s : p_good_to_bad;
  const double to_good = continuous ? rate_bad_to_good_per_s : p_bad_to_good;
  const double sum = to_bad + to_good;
  return sum > 0.0 ? to_bad / sum : 0.0;
}

double GilbertElliottParams::stationary_loss() const {
  const double pi_b = stationary_bad();
  return (1.0 - pi_b) * loss_in_good + pi_b * loss_in_bad;
}

namespace {

/// pi_B for a long-run loss `loss_rate`; nullopt if outside [k, h).
std::optional<double> bad_share(double loss_rate, double loss_in_good, double loss_in_bad) {
  if (!(loss_in_bad > loss_in_good) || loss_rate < loss_in_good || !(loss_rate < loss_in_bad)) {
    return std::nullopt;
  }
  return (loss_rate - loss_in_good) / (loss_in_bad - loss_in_good);
}

}  // namespace

std::optional<GilbertElliottParams> gilbert_elliott_from_burst_messages(double loss_rate,
                                                                        double mean_burst_messages,
                                                                        double loss_in_good,
                                                                        double loss_in_bad) {
  const auto pi_b = bad_share(loss_rate, loss_in_good, loss_in_bad);
  if (!pi_b || !(mean_burst_messages >= 1.0)) return std::nullopt;
  GilbertElliottParams p;
  p.loss_in_good = loss_in_good;
  p.loss_in_bad = loss_in_bad;
  p.p_bad_to_good = 1.0 / mean_burst_messages;
  p.p_good_to_bad = *pi_b * p.p_bad_to_good / (1.0 - *pi_b);
  if (p.p_good_to_bad > 1.0) return std::nullopt;
  return p;
}

std::optional<GilbertElliottParams> gilbert_elliott_from_burst_seconds(double loss_rate,
                                                                       double mean_burst_s,
                                                                       double loss_in_good,
                                                                       double loss_in_bad) {
  const auto pi_b = bad_share(loss_rate, loss_in_good, loss_in_bad);
  if (!pi_b || !(mean_burst_s > 0.0)) return std::nullopt;
  GilbertElliottParams p;
  p.continuous = true;
  p.loss_in_good = loss_in_good;
  p.loss_in_bad = loss_in_bad;
  p.rate_bad_to_good_per_s = 1.0 / mean_burst_s;
  p.rate_good_to_bad_per_s = *pi_b * p.rate_bad_to_good_per_s / (1.0 - *pi_b);
  return p;
}

bool GilbertElliottLoss::lose(FaultRng& rng, double t_s) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (params_.continuous) {
    // First message: start from the stationary distribution; later: the exact transition
    // over dt (header comment).
    const double pi_b = params_.stationary_bad();
    double p_bad = pi_b;
    if (last_t_s_) {
      const double dt = std::max(0.0, t_s - *last_t_s_);
      const double decay =
          std::exp(-(params_.rate_good_to_bad_per_s + params_.rate_bad_to_good_per_s) * dt);
      p_bad = bad_ ? pi_b + (1.0 - pi_b) * decay : pi_b * (1.0 - decay);
    }
    last_t_s_ = t_s;
    bad_ = u(rng) < p_bad;
  } else {
    const double flip = bad_ ? params_.p_bad_to_good : params_.p_good_to_bad;
    if (u(rng) < flip) bad_ = !bad_;
  }
  return u(rng) < (bad_ ? params_.loss_in_bad : params_.loss_in_good);
}

FaultEngine::FaultEngine(FaultEngineConfig config)
    : config_(std::move(config)), states_(config_.rules.size()), rng_(config_.seed) {
  for (std::size_t i = 0; i < config_.rules.size(); ++i) {
    if (config_.rules[i].gilbert_elliott) {
      states_[i].gilbert_elliott.emplace(*config_.rules[i].gilbert_elliott);
    }
  }
}

bool FaultEngine::matches(const FaultRuleSpec& rule, const FaultMessage& message) const {
  if (message.traffic == TrafficClass::kDiscovery && !config_.include_discovery) return false;
  if (rule.direction != FaultDirection::kBoth && rule.direction != message.direction) {
    return false;
  }
  if (rule.topics.empty()) return true;
  for (const std::string& topic : message.topics) {
    if (std::find(rule.topics.begin(), rule.topics.end(), topic) != rule.topics.end()) {
      return true;
    }
  }
  return false;
}

FaultDecision FaultEngine::decide(const FaultMessage& message) {
  FaultDecision d;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < config_.rules.size(); ++i) {
    const FaultRuleSpec& rule = config_.rules[i];
    if (!matches(rule, message)) continue;
    d.matched = true;
    for (const BlackoutWindow& w : rule.blackouts) {
      if (message.t_s >= w.start_s && message.t_s < w.start_s + w.duration_s) {
        d.blacked_out = true;
        return d;
      }
    }
    bool lost = false;
    if (rule.bernoulli_p) lost = u(rng_) < *rule.bernoulli_p;
    if (states_[i].gilbert_elliott) {
      lost = states_[i].gilbert_elliott->lose(rng_, message.t_s) || lost;
    }
    if (lost) {
      d.dropped = true;
      return d;
    }
    double delay_ms = rule.delay_ms;
    if (rule.jitter_ms > 0.0) {
      double j = 0.0;
      if (rule.jitter_shape == JitterShape::kUniform) {
        j = std::uniform_real_distribution<double>(-rule.jitter_ms, rule.jitter_ms)(rng_);
      } else {
        j = std::clamp(std::normal_distribution<double>(0.0, rule.jitter_ms / 3.0)(rng_),
                       -rule.jitter_ms, rule.jitter_ms);
      }
      delay_ms = std::max(0.0, delay_ms + j);
    }
    if (rule.duplicate_p > 0.0 && u(rng_) < rule.duplicate_p) d.duplicated = true;
    if (rule.reorder_p > 0.0 && u(rng_) < rule.reorder_p) {
      d.reordered = true;
      delay_ms += rule.reorder_window_ms;
    }
    d.delay += std::chrono::nanoseconds(std::llround(delay_ms * 1e6));
  }
  return d;
}

}  // namespace alongside::dds
