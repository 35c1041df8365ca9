#include "services/traffic/traffic_core.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/ais/units.h"
#include "services/common/ship.h"

namespace alongside::traffic {
namespace {

using std::numbers::pi;

constexpr std::size_t kMaxVessels = 100'000;
constexpr double kMaxAreaM = 1e6;
/// A vessel checks the box edge at least this often while it moves, scenario s.
constexpr double kEdgeCheckS = 2.0;
/// Share of class A vessels lying still (moored or at anchor).
constexpr double kStillFraction = 0.05;

double wrap_pi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

/// One kind of ship: its ITU type, hull size range (m) and speed range (kn).
struct ShipKind {
  std::uint8_t ship_type;
  double length_lo_m, length_hi_m, beam_lo_m, beam_hi_m;
  double speed_lo_kn, speed_hi_kn;
  double weight;  ///< relative share within its AIS class
};

// Class A: cargo, tanker, passenger, fishing, tug, high-speed craft.
constexpr std::array<ShipKind, 6> kClassA{{
    {70, 90, 200, 14, 32, 10, 16, 0.40},
    {80, 100, 250, 18, 44, 9, 14, 0.20},
    {60, 50, 150, 12, 28, 12, 20, 0.10},
    {30, 20, 60, 6, 12, 2, 9, 0.15},
    {52, 20, 40, 8, 12, 4, 10, 0.10},
    {40, 25, 40, 8, 12, 20, 30, 0.05},
}};
// Class B: pleasure craft, sailing, small fishing boats.
constexpr std::array<ShipKind, 3> kClassB{{
    {37, 6, 20, 2.5, 6, 4, 15, 0.5},
    {36, 8, 18, 3, 5, 3, 7, 0.3},
    {30, 8, 15, 3, 6, 2, 8, 0.2},
}};

constexpr std::array<const char*, 16> kNameFirst{
    "NORDIC", "POLAR", "FJORD",  "ATLANTIC", "VIKING", "ARCTIC", "SILVER", "BLUE",
    "NORTH",  "OCEAN", "BERGEN", "SKAGEN",   "HAVORN", "STORM",  "GOLDEN", "KYST"};
constexpr std::array<const char*, 16> kNameSecond{
    "STAR",  "TRADER", "SPIRIT", "EXPRESS", "FISHER", "WIND",  "SEA",   "CARRIER",
    "QUEEN", "BAY",    "HAWK",   "PIONEER", "DAWN",   "LIGHT", "VIKEN", "SUND"};
constexpr std::array<const char*, 10> kDestinations{
    "TRONDHEIM", "BERGEN", "KRISTIANSUND", "ALESUND",   "BODO",
    "TROMSO",    "OSLO",   "HAMBURG",      "ROTTERDAM", "MOLDE"};

template <std::size_t N>
const ShipKind& pick_kind(const std::array<ShipKind, N>& kinds, double u) {
  double acc = 0.0;
  for (const ShipKind& k : kinds) {
    acc += k.weight;
    if (u < acc) return k;
  }
  return kinds.back();
}

/// A 7-digit IMO number with its check digit: the six leading digits weighted 7..2, sum mod 10.
std::uint32_t imo_number(std::uint32_t six_digits) {
  std::uint32_t sum = 0, rest = six_digits;
  for (std::uint32_t weight = 2; weight <= 7; ++weight) {
    sum += (rest % 10) * weight;
    rest /= 10;
  }
  return six_digits * 10 + sum % 10;
}

void require(bool ok, const std::string& field, const std::string& value,
             const std::string& expected) {
  if (!ok) {
    throw std::invalid_argument("traffic: " + field + " = " + value + ": expected " + expected);
  }
}

}  // namespace

bool picked(std::size_t i, double fraction) {
  const auto a = static_cast<std::uint64_t>(std::floor(static_cast<double>(i) * fraction));
  const auto b = static_cast<std::uint64_t>(std::floor(static_cast<double>(i + 1) * fraction));
  return b > a;
}

std::uint64_t TrafficSim::Rng::next() {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double TrafficSim::Rng::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

double TrafficSim::Rng::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

TrafficSim::TrafficSim(const TrafficOptions& o) : options_(o) {
  require(o.vessels >= 1 && o.vessels <= kMaxVessels, "vessels", std::to_string(o.vessels),
          "[1, 100000]");
  const std::uint64_t last = static_cast<std::uint64_t>(o.first_mmsi) + o.vessels - 1;
  require(o.first_mmsi >= 100'000'000U && last <= 999'999'999ULL, "first_mmsi",
          std::to_string(o.first_mmsi),
          "9 digits with first_mmsi + vessels - 1 <= 999999999 (last would be " +
              std::to_string(last) + ")");
  for (std::uint32_t avoid : o.avoid_mmsi) {
    require(avoid < o.first_mmsi || avoid > last, "first_mmsi", std::to_string(o.first_mmsi),
            "a range [" + std::to_string(o.first_mmsi) + ", " + std::to_string(last) +
                "] without the fleet's MMSI " + std::to_string(avoid));
  }
  require(std::isfinite(o.area_m) && o.area_m > 0.0 && o.area_m <= kMaxAreaM, "area_m",
          std::to_string(o.area_m), "(0, 1e6] m");
  require(std::isfinite(o.centre_north_m) && std::abs(o.centre_north_m) <= kMaxAreaM,
          "centre_north_m", std::to_string(o.centre_north_m), "[-1e6, 1e6] m");
  require(std::isfinite(o.centre_east_m) && std::abs(o.centre_east_m) <= kMaxAreaM, "centre_east_m",
          std::to_string(o.centre_east_m), "[-1e6, 1e6] m");
  require(std::isfinite(o.not_available_fraction) && o.not_available_fraction >= 0.0 &&
              o.not_available_fraction <= 1.0,
          "not_available_fraction", std::to_string(o.not_available_fraction), "[0, 1]");
  require(
      std::isfinite(o.class_b_fraction) && o.class_b_fraction >= 0.0 && o.class_b_fraction <= 1.0,
      "class_b_fraction", std::to_string(o.class_b_fraction), "[0, 1]");

  const double half_m = 0.5 * o.area_m;
  identities_.reserve(o.vessels);
  vessels_.reserve(o.vessels);
  for (std::size_t i = 0; i < o.vessels; ++i) {
    Vessel v;
    v.rng.state = o.seed * 0x2545F4914F6CDD1DULL + static_cast<std::uint64_t>(i);
    (void)v.rng.next();
    TrafficIdentity id;
    id.mmsi = o.first_mmsi + static_cast<std::uint32_t>(i);
    id.ais_class = picked(i, o.class_b_fraction) ? ais::AisClass::kB : ais::AisClass::kA;
    id.motion_not_available = picked(i, o.not_available_fraction);
    const bool class_a = id.ais_class == ais::AisClass::kA;
    const ShipKind& kind =
        class_a ? pick_kind(kClassA, v.rng.uniform()) : pick_kind(kClassB, v.rng.uniform());
    id.ship_type = kind.ship_type;
    const double length_m = v.rng.uniform(kind.length_lo_m, kind.length_hi_m);
    const double beam_m = v.rng.uniform(kind.beam_lo_m, kind.beam_hi_m);
    const auto bow =
        static_cast<std::uint16_t>(std::max(1.0, std::round(length_m * v.rng.uniform(0.6, 0.85))));
    id.to_bow_m = bow;
    id.to_stern_m =
        static_cast<std::uint16_t>(std::max(1.0, std::round(length_m) - static_cast<double>(bow)));
    const auto port = static_cast<std::uint8_t>(std::max(1.0, std::round(0.5 * beam_m)));
    id.to_port_m = port;
    id.to_starboard_m =
        static_cast<std::uint8_t>(std::max(1.0, std::round(beam_m) - static_cast<double>(port)));

    std::string name = std::string(kNameFirst[v.rng.next() % kNameFirst.size()]) + " " +
                       kNameSecond[v.rng.next() % kNameSecond.size()];
    const std::string number = " " + std::to_string(1 + v.rng.next() % 99);
    if (name.size() + number.size() <= 20) name += number;
    id.name = name;
    id.call_sign = std::string("L") + static_cast<char>('A' + v.rng.next() % 26) +
                   std::to_string(1000 + v.rng.next() % 9000);
    const bool still = class_a && v.rng.uniform() < kStillFraction;
    if (class_a) {
      id.imo = imo_number(static_cast<std::uint32_t>(900'000 + v.rng.next() % 99'999));
      id.draught_m =
          std::round(std::clamp(length_m * v.rng.uniform(0.04, 0.07), 1.0, 25.5) * 10.0) / 10.0;
      id.destination = kDestinations[v.rng.next() % kDestinations.size()];
      if (still) {
        id.navigation_status = v.rng.uniform() < 0.5 ? ais::NavigationStatus::kMoored
                                                     : ais::NavigationStatus::kAtAnchor;
      } else if (kind.ship_type == 30) {
        id.navigation_status = ais::NavigationStatus::kEngagedInFishing;
      } else {
        id.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
      }
    }

    v.k.p_n_m = Eigen::Vector2d(o.centre_north_m + v.rng.uniform(-half_m, half_m),
                                o.centre_east_m + v.rng.uniform(-half_m, half_m));
    v.k.course_rad = v.rng.uniform(0.0, 2.0 * pi);
    v.k.speed_mps =
        still ? 0.0 : ais::knots_to_mps(v.rng.uniform(kind.speed_lo_kn, kind.speed_hi_kn));
    v.k.crab_rad = ais::deg_to_rad(v.rng.uniform(-3.0, 3.0));
    // Big ships turn slowly (0.3-0.6 deg/s), small craft at 1-3 deg/s.
    v.turn_rate_mag_radps =
        ais::deg_to_rad(length_m > 100.0 ? v.rng.uniform(0.3, 0.6) : v.rng.uniform(1.0, 3.0));
    v.next_turn_t_s = -kMeanTurnGapS * std::log(1.0 - v.rng.uniform());
    // A vessel placed inside its edge margin sails inwards there (mirrored course), so that
    // it never meets the edge closer than the margin heading out.
    if (v.k.speed_mps > 0.0) {
      const double margin_m = std::min(2.0 * v.k.speed_mps / v.turn_rate_mag_radps, 0.5 * half_m);
      const Eigen::Vector2d d = v.k.p_n_m - Eigen::Vector2d(o.centre_north_m, o.centre_east_m);
      double c = std::cos(v.k.course_rad), s = std::sin(v.k.course_rad);
      if (std::abs(d.x()) > half_m - margin_m && d.x() * c > 0.0) c = -c;
      if (std::abs(d.y()) > half_m - margin_m && d.y() * s > 0.0) s = -s;
      v.k.course_rad = std::atan2(s, c);
    }
    identities_.push_back(std::move(id));
    vessels_.push_back(v);
  }
}

void TrafficSim::start_turn(Vessel& v, double angle_rad, double rate_mag_radps) {
  v.turn_left_rad = std::abs(angle_rad);
  v.k.turn_rate_radps = angle_rad >= 0.0 ? rate_mag_radps : -rate_mag_radps;
  if (v.turn_left_rad <= 0.0) v.k.turn_rate_radps = 0.0;
}

void TrafficSim::check_edge(Vessel& v) {
  if (v.k.speed_mps <= 0.0 || v.returning) return;
  const double half_m = 0.5 * options_.area_m;
  const double radius_m = v.k.speed_mps / v.turn_rate_mag_radps;
  const double margin_m = std::min(2.0 * radius_m, 0.5 * half_m);
  const Eigen::Vector2d d =
      v.k.p_n_m - Eigen::Vector2d(options_.centre_north_m, options_.centre_east_m);
  const double c = std::cos(v.k.course_rad), s = std::sin(v.k.course_rad);
  const bool out_north = std::abs(d.x()) > half_m - margin_m && d.x() * c > 0.0;
  const bool out_east = std::abs(d.y()) > half_m - margin_m && d.y() * s > 0.0;
  if (!out_north && !out_east) return;
  // Back towards the centre, give or take 30 deg; replaces a random turn under way.
  const double target_rad = std::atan2(-d.y(), -d.x()) + v.rng.uniform(-0.5, 0.5);
  start_turn(v, wrap_pi(target_rad - v.k.course_rad),
             std::max(v.turn_rate_mag_radps, 2.0 * v.k.speed_mps / margin_m));
  v.returning = true;
}

const TrafficKinematics& TrafficSim::advance(std::size_t i, double t_s) {
  Vessel& v = vessels_.at(i);
  TrafficKinematics& k = v.k;
  if (!(t_s > k.t_s)) return k;
  if (k.speed_mps <= 0.0) {
    k.t_s = t_s;
    return k;
  }
  while (k.t_s < t_s) {
    const bool turning = v.turn_left_rad > 0.0;
    double end_s = std::min(t_s, k.t_s + kEdgeCheckS);
    if (turning) {
      end_s = std::min(end_s, k.t_s + v.turn_left_rad / std::abs(k.turn_rate_radps));
    } else {
      end_s = std::min(end_s, std::max(v.next_turn_t_s, k.t_s));
    }
    const double dt_s = end_s - k.t_s;
    const double chi0 = k.course_rad;
    if (turning) {
      const double r = k.turn_rate_radps;
      const double chi1 = chi0 + r * dt_s;
      k.p_n_m += (k.speed_mps / r) *
                 Eigen::Vector2d(std::sin(chi1) - std::sin(chi0), std::cos(chi0) - std::cos(chi1));
      k.course_rad = wrap_pi(chi1);
      v.turn_left_rad -= std::abs(r) * dt_s;
      if (v.turn_left_rad <= 1e-12) {
        v.turn_left_rad = 0.0;
        k.turn_rate_radps = 0.0;
        v.returning = false;
        v.next_turn_t_s = end_s - kMeanTurnGapS * std::log(1.0 - v.rng.uniform());
      }
    } else {
      k.p_n_m += k.speed_mps * dt_s * Eigen::Vector2d(std::cos(chi0), std::sin(chi0));
    }
    k.t_s = end_s;
    if (v.turn_left_rad <= 0.0 && k.t_s >= v.next_turn_t_s) {
      // A random turn: 20-120 deg to either side.
      const double angle_rad = ais::deg_to_rad(v.rng.uniform(20.0, 120.0));
      start_turn(v, v.rng.uniform() < 0.5 ? angle_rad : -angle_rad, v.turn_rate_mag_radps);
      v.next_turn_t_s = std::numeric_limits<double>::infinity();
    }
    check_edge(v);
  }
  return k;
}

ais::PositionFix TrafficSim::position_fix(std::size_t i, double t_s,
                                          const ais::LocalNedFrame& frame,
                                          std::uint64_t sequence_number,
                                          std::int64_t source_time_ns) {
  const TrafficKinematics& k = advance(i, t_s);
  const TrafficIdentity& id = identities_.at(i);
  const bool class_a = id.ais_class == ais::AisClass::kA;
  ais::PositionFix fix;
  fix.mmsi = id.mmsi;
  fix.ais_class = id.ais_class;
  fix.sequence_number = sequence_number;
  fix.source_time_ns = source_time_ns;
  if (class_a) fix.navigation_status = id.navigation_status;  // message 18 has none
  if (class_a && !id.motion_not_available) fix.rate_of_turn_radps = k.turn_rate_radps;
  if (!id.motion_not_available) fix.sog_mps = k.speed_mps;
  fix.position_accuracy_high = false;
  const ais::GeoPoint point = frame.to_geodetic_2d(k.p_n_m);
  fix.position = point;
  if (!id.motion_not_available) {
    if (k.speed_mps >= service::kCourseMinSpeedMps) {
      fix.cog_rad = ais::wrap_rad_2pi(frame.heading_at(point, k.course_rad));
    }
    fix.heading_rad = ais::wrap_rad_2pi(frame.heading_at(point, k.course_rad + k.crab_rad));
  }
  fix.utc_second = ais::utc_second_of(source_time_ns);
  if (class_a) fix.special_manoeuvre = false;
  fix.raim = false;
  return fix;
}

ais::StaticVoyageData TrafficSim::static_voyage_data(std::size_t i, std::uint64_t sequence_number,
                                                     std::int64_t source_time_ns) const {
  const TrafficIdentity& id = identities_.at(i);
  ais::StaticVoyageData d;
  d.mmsi = id.mmsi;
  d.ais_class = id.ais_class;
  d.sequence_number = sequence_number;
  d.source_time_ns = source_time_ns;
  d.imo = id.imo;
  d.call_sign = id.call_sign;
  d.name = id.name;
  d.ship_type = id.ship_type;
  d.to_bow_m = id.to_bow_m;
  d.to_stern_m = id.to_stern_m;
  d.to_port_m = id.to_port_m;
  d.to_starboard_m = id.to_starboard_m;
  if (id.ais_class == ais::AisClass::kA) {
    d.epfd_type = 1;  // GPS
    d.draught_m = id.draught_m;
    d.destination = id.destination;
    // A fixed ETA per vessel, from its MMSI.
    d.eta_month = static_cast<std::uint8_t>(1 + id.mmsi % 12);
    d.eta_day = static_cast<std::uint8_t>(1 + id.mmsi % 28);
    d.eta_hour = static_cast<std::uint8_t>(id.mmsi % 24);
    d.eta_minute = static_cast<std::uint8_t>((id.mmsi / 7) % 60);
  }
  return d;
}

}  // namespace alongside::traffic
