#include "common/sim/link_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/ais/local_ned_frame.h"
#include "common/ais/units.h"
#include "common/model/angles.h"
#include "common/nmea/ais_time.h"
#include "common/nmea/aivdm.h"

namespace alongside::sim {
namespace {

// Below this speed over ground an AIS report has no course (services/common/ship.h).
constexpr double kCourseMinSpeedMps = 1e-4;

std::uint64_t split_mix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// The leader's MMSI in its simulated reports (any valid one: it is never shown).
constexpr std::uint32_t kLeaderMmsi = 257'000'100;

// Control steps per period (0: every step).
long steps_per(double period_s, double dt_s) {
  return period_s > 0.0 ? std::max(1L, std::lround(period_s / dt_s)) : 1L;
}

[[noreturn]] void codec_error(const ais::FieldError& e) {
  throw std::invalid_argument("AIS leader report: " + e.message());
}

}  // namespace

double class_a_report_interval_s(double sog_mps, double rate_of_turn_radps,
                                 double changing_course_rate_radps) {
  const double sog_kn = ais::mps_to_knots(sog_mps);
  const bool turning = std::abs(rate_of_turn_radps) > changing_course_rate_radps;
  if (sog_kn > 23.0) return 2.0;
  if (sog_kn > 14.0) return turning ? 2.0 : 6.0;
  return turning ? 10.0 / 3.0 : 10.0;
}

control::PoseSample ais_leader_report(std::int64_t source_time_ns, const Eigen::Vector3d& eta_n,
                                      const Eigen::Vector2d& ground_velocity_n,
                                      double rate_of_turn_radps, const ais::LocalNedFrame& frame,
                                      bool quantize, std::uint8_t* utc_second) {
  ais::PositionFix fix;
  fix.mmsi = kLeaderMmsi;
  fix.source_time_ns = source_time_ns;
  fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
  const ais::GeoPoint at = frame.to_geodetic_2d(eta_n.head<2>());
  fix.position = at;
  fix.heading_rad = ais::wrap_rad_2pi(frame.heading_at(at, eta_n.z()));
  const double speed = ground_velocity_n.norm();
  fix.sog_mps = speed;
  if (speed >= kCourseMinSpeedMps) {
    fix.cog_rad = ais::wrap_rad_2pi(
        frame.heading_at(at, std::atan2(ground_velocity_n.y(), ground_velocity_n.x())));
  }
  fix.rate_of_turn_radps = rate_of_turn_radps;
  fix.utc_second = ais::utc_second_of(source_time_ns);
  fix.special_manoeuvre = false;
  const ais::Result<ais::PositionReport> sent = ais::encode(fix);
  if (!sent) codec_error(sent.error());
  const ais::Result<ais::PositionFix> got =
      ais::decode(quantize ? nmea::quantize(sent.value()) : sent.value());
  if (!got) codec_error(got.error());
  const ais::PositionFix& f = got.value();
  if (utc_second != nullptr) *utc_second = f.utc_second.value_or(ais::kUtcSecondNotAvailable);

  control::PoseSample r;
  r.source_time_ns = source_time_ns;
  const Eigen::Vector2d ne = frame.to_ned_2d(*f.position);
  const double psi = frame.heading_in_frame(*f.position, *f.heading_rad);
  r.eta_n << ne.x(), ne.y(), eta_n.z() + model::wrap_to_pi(psi - eta_n.z());
  r.rate_of_turn_radps = f.rate_of_turn_radps;
  if (f.sog_mps && *f.sog_mps == 0.0) {
    r.ground_velocity_n = Eigen::Vector2d::Zero();
  } else if (f.sog_mps && f.cog_rad && speed >= kCourseMinSpeedMps) {
    r.ground_velocity_n =
        ais::course_velocity_n(*f.sog_mps, frame.heading_in_frame(*f.position, *f.cog_rad));
  }
  return r;
}

LeaderReporter::LeaderReporter(const LinkModel& link, double control_period_s)
    : link_(link), dt_s_(control_period_s) {
  if (!(control_period_s > 0.0)) {
    throw std::invalid_argument("LeaderReporter: control_period_s must be > 0");
  }
  if (link.ais) {
    frame_ = std::make_unique<ais::LocalNedFrame>(link.ais->origin);
    every_ = steps_per(link.ais->report_period_s, dt_s_);
    nominal_period_s_ = link.ais->class_a_intervals ? 10.0 : static_cast<double>(every_) * dt_s_;
  } else {
    every_ = steps_per(link.report_period_s, dt_s_);
    nominal_period_s_ = static_cast<double>(every_) * dt_s_;
  }
}

LeaderReporter::~LeaderReporter() = default;

std::optional<LeaderTransmission> LeaderReporter::at_step(long k, std::int64_t now_ns,
                                                          const Eigen::Vector3d& eta_n,
                                                          const Eigen::Vector2d& ground_velocity_n,
                                                          double rate_of_turn_radps) {
  const bool gnss = link_.ais && link_.ais->fix_on_utc_second;
  if (gnss) {
    // A 1 Hz fix at every whole second: the step at the second, or the first step after it.
    constexpr std::int64_t kSecondNs = 1'000'000'000;
    std::int64_t second_ns = now_ns / kSecondNs * kSecondNs;
    if (second_ns > now_ns) second_ns -= kSecondNs;  // floor before the epoch
    if (!fix_ || fix_->time_ns < second_ns) {
      previous_fix_ = fix_;
      fix_ = Fix{now_ns, eta_n, ground_velocity_n, rate_of_turn_radps};
    }
  }
  bool due = false;
  if (link_.ais && link_.ais->class_a_intervals) {
    const double t = static_cast<double>(k) * dt_s_;
    const double half = 0.5 * dt_s_ + 1e-9;
    if (!last_due_s_) {
      due = true;
      last_due_s_ = t;
    } else {
      const double next =
          *last_due_s_ + class_a_report_interval_s(ground_velocity_n.norm(), rate_of_turn_radps,
                                                   link_.ais->changing_course_rate_radps);
      if (t >= next - half) {
        due = true;
        // On time: keep the ideal schedule (3 1/3 s on a 0.05 s grid is 3.35, 3.3, 3.35, ...);
        // late because the interval shrank: from now.
        last_due_s_ = t > next + half ? t : next;
      }
    }
  } else {
    due = k % every_ == 0;
  }
  if (!due) return std::nullopt;
  LeaderTransmission out;
  out.transmit_ns = now_ns;
  if (link_.ais) {
    // The latest fix older than the transmission (this second's is not out yet); at the
    // first step there is only this step's.
    Fix f{now_ns, eta_n, ground_velocity_n, rate_of_turn_radps};
    if (gnss) f = (fix_->time_ns < now_ns || !previous_fix_) ? *fix_ : *previous_fix_;
    std::uint8_t second = ais::kUtcSecondNotAvailable;
    out.sample = ais_leader_report(f.time_ns, f.eta_n, f.ground_velocity_n, f.rate_of_turn_radps,
                                   *frame_, link_.ais->quantize, &second);
    out.utc_second = second;
  } else {
    out.sample = leader_report(now_ns, eta_n, ground_velocity_n, rate_of_turn_radps, link_);
  }
  return out;
}

double quantize(double x, double quantum) {
  return quantum > 0.0 ? std::round(x / quantum) * quantum : x;
}

control::PoseSample leader_report(std::int64_t source_time_ns, const Eigen::Vector3d& eta_n,
                                  const Eigen::Vector2d& ground_velocity_n,
                                  double rate_of_turn_radps, const LinkModel& link) {
  control::PoseSample r;
  r.source_time_ns = source_time_ns;
  r.eta_n = eta_n;
  r.rate_of_turn_radps = rate_of_turn_radps;
  const bool exact = link.position_quantum_m == 0.0 && link.heading_quantum_rad == 0.0 &&
                     link.speed_quantum_mps == 0.0;
  if (exact) {
    // No rounding: the velocity as it is (bit for bit, so an exact link at every step is the
    // simulator without a link).
    if (ground_velocity_n.norm() >= kCourseMinSpeedMps) r.ground_velocity_n = ground_velocity_n;
    return r;
  }
  r.eta_n.x() = quantize(eta_n.x(), link.position_quantum_m);
  r.eta_n.y() = quantize(eta_n.y(), link.position_quantum_m);
  r.eta_n.z() = quantize(eta_n.z(), link.heading_quantum_rad);
  const double speed = ground_velocity_n.norm();
  const double sog = quantize(speed, link.speed_quantum_mps);
  if (sog == 0.0) {
    r.ground_velocity_n = Eigen::Vector2d::Zero();
  } else if (speed >= kCourseMinSpeedMps) {
    const double cog = quantize(std::atan2(ground_velocity_n.y(), ground_velocity_n.x()),
                                link.heading_quantum_rad);
    r.ground_velocity_n = sog * Eigen::Vector2d(std::cos(cog), std::sin(cog));
  }
  return r;
}

ReportChannel::ReportChannel(const LinkModel& link, double report_period_s, std::uint64_t seed)
    : link_(link), rng_(seed) {
  const double rate = link.loss_rate;
  if (link.mean_burst_s > 0.0 && rate > 0.0 && rate < 1.0) {
    p_bad_to_good_ = std::min(1.0, report_period_s / link.mean_burst_s);
    p_good_to_bad_ = std::min(1.0, rate / (1.0 - rate) * p_bad_to_good_);
    bad_ = uniform() < rate;  // the stationary distribution
  }
}

double ReportChannel::uniform() { return static_cast<double>(split_mix(rng_) >> 11) * 0x1.0p-53; }

bool ReportChannel::lose() {
  const double rate = link_.loss_rate;
  if (rate <= 0.0) return false;
  if (rate >= 1.0) return true;
  if (link_.mean_burst_s <= 0.0) return uniform() < rate;
  bad_ = bad_ ? !(uniform() < p_bad_to_good_) : uniform() < p_good_to_bad_;
  return bad_;
}

void ReportChannel::send(const control::PoseSample& report) {
  send(LeaderTransmission{report, report.source_time_ns, std::nullopt});
}

void ReportChannel::send(const LeaderTransmission& sent) {
  const control::PoseSample& report = sent.sample;
  ++counts_.sent;
  const double t_s = static_cast<double>(sent.transmit_ns) * 1e-9;
  counts_.sent_times_s.push_back(t_s);
  // The loss chain steps at every report, a blackout's too (it runs on the radio's time).
  const bool lost = lose();
  for (const Blackout& b : link_.blackouts) {
    if (t_s >= b.start_s - 1e-9 && t_s < b.start_s + b.duration_s - 1e-9) {
      ++counts_.blacked_out;
      return;
    }
  }
  if (lost) {
    ++counts_.lost;
    return;
  }
  const double delay_s = link_.delay_s + (link_.jitter_s > 0.0 ? uniform() * link_.jitter_s : 0.0);
  const std::int64_t arrival_ns = sent.transmit_ns + std::llround(delay_s * 1e9);
  in_flight_.push_back({arrival_ns, counts_.sent, report});
  if (!link_.ais) return;
  // AIS gives only the UTC second of the fix: the receiver stamps the report with its arrival,
  // or with the fix time that second gives (the arrival if the report has none).
  std::int64_t& stamp_ns = in_flight_.back().report.source_time_ns;
  switch (link_.ais->time_stamp) {
    case AisReportingModel::TimeStamp::kArrival:
      stamp_ns = arrival_ns;
      break;
    case AisReportingModel::TimeStamp::kUtcSecond:
      stamp_ns = sent.utc_second
                     ? nmea::ais_fix_time_ns(arrival_ns, *sent.utc_second).value_or(arrival_ns)
                     : arrival_ns;
      break;
    case AisReportingModel::TimeStamp::kSource:
      break;
  }
}

bool ReportChannel::deliver(std::int64_t now_ns) {
  if (in_flight_.empty()) return false;
  // Arrived by now, in arrival order (ties: in the order sent).
  auto arrived = std::partition(in_flight_.begin(), in_flight_.end(),
                                [now_ns](const InFlight& f) { return f.arrival_ns > now_ns; });
  if (arrived == in_flight_.end()) return false;
  std::sort(arrived, in_flight_.end(), [](const InFlight& a, const InFlight& b) {
    return a.arrival_ns != b.arrival_ns ? a.arrival_ns < b.arrival_ns : a.order < b.order;
  });
  bool fresh = false;
  for (auto it = arrived; it != in_flight_.end(); ++it) {
    if (newest_ && it->report.source_time_ns <= newest_->source_time_ns) {
      ++counts_.out_of_order;
      continue;
    }
    previous_ = newest_;
    newest_ = it->report;
    ++counts_.accepted;
    fresh = true;
  }
  in_flight_.erase(arrived, in_flight_.end());
  return fresh;
}

}  // namespace alongside::sim
