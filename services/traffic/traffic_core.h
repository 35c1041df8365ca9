#pragma once
// The math of alongside-traffic, apart from its DDS shell: N simulated AIS vessels moving in a
// box of the fleet's local NED plane, and what their transponders say (PositionReport,
// StaticVoyageData). Eigen, ais and the service ship helpers only; no DDS, no logging.
//
// Tracks: each vessel sails legs of constant course chi (rad, from the frame's N axis towards
// E) and speed U (m/s); a turn runs at a constant rate r (rad/s, + to starboard) until the
// course has changed by the turn's angle. Over a time step dt the position integrates exactly:
//   straight:  p_n += U dt [cos chi, sin chi]
//   turning:   p_n += (U / r) [sin(chi + r dt) - sin chi, cos chi - cos(chi + r dt)],
//              chi += r dt
// Turns come at random (exponential gaps, mean kMeanTurnGapS, at the vessel's own rate: 0.3-0.6
// deg/s for ships over 100 m, 1-3 deg/s for the others) and when the vessel comes within a
// margin m = min(2 U / |r|, a quarter of the box side) of the box edge heading out: it then
// turns back towards the box centre (give or take 30 deg) at max(|r|, 2 U / m), a turn radius
// of at most m / 2, so that it stays inside the box. A vessel placed inside its margin at the
// start sails inwards there.
//
// Everything is deterministic from the seed: vessel i draws from its own generator seeded by
// (seed, i), so vessel i's track does not depend on how many vessels there are. The class B
// and 'not available' vessels are spread evenly over the indices (exactly floor(N f) of them).

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/ais/position_fix.h"

namespace alongside::traffic {

/// Mean gap between two random turns of a vessel under way, scenario s.
inline constexpr double kMeanTurnGapS = 240.0;

/// What the traffic is; every field is checked by the TrafficSim constructor.
struct TrafficOptions {
  std::size_t vessels = 1000;              ///< [1, 100000]
  std::uint32_t first_mmsi = 257'100'000;  ///< vessel i has first_mmsi + i; 9 digits
  std::uint64_t seed = 1;
  double area_m = 4000.0;       ///< side of the square box, m, (0, 1e6]
  double centre_north_m = 0.0;  ///< box centre in the local NED plane, m
  double centre_east_m = 0.0;
  /// Fraction of vessels whose transponder has no heading, SOG or COG (511, 102.3, 360 on the
  /// wire), [0, 1].
  double not_available_fraction = 0.1;
  double class_b_fraction = 0.3;  ///< fraction that are AIS class B, [0, 1]
  /// MMSIs the traffic must not use (the fleet's own ships).
  std::vector<std::uint32_t> avoid_mmsi;
};

/// Who a traffic vessel is (its StaticVoyageData apart from the sequence and time).
struct TrafficIdentity {
  std::uint32_t mmsi = 0;
  ais::AisClass ais_class = ais::AisClass::kA;
  std::string name;       ///< AIS six-bit set, <= 20 characters
  std::string call_sign;  ///< <= 7 characters
  std::uint32_t imo = 0;  ///< class A: 7 digits; class B: 0 (n/a)
  std::uint8_t ship_type = 0;
  std::uint16_t to_bow_m = 0, to_stern_m = 0;
  std::uint8_t to_port_m = 0, to_starboard_m = 0;
  double draught_m = 0.0;   ///< class A; 0 (n/a) for class B
  std::string destination;  ///< class A; empty for class B
  ais::NavigationStatus navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
  /// Heading, SOG and COG are sent as 'not available'.
  bool motion_not_available = false;
};

/// Where a traffic vessel is and how it moves, in the local NED plane.
struct TrafficKinematics {
  double t_s = 0.0;
  Eigen::Vector2d p_n_m = Eigen::Vector2d::Zero();  ///< [N, E], m
  double course_rad = 0.0;                          ///< chi, frame N towards E, any range
  double speed_mps = 0.0;                           ///< U >= 0
  double turn_rate_radps = 0.0;                     ///< r while turning, else 0
  /// Heading minus course (a steady crab angle from wind and current), rad.
  double crab_rad = 0.0;
};

class TrafficSim {
 public:
  /// @throws std::invalid_argument naming the field and the value: vessels outside [1, 100000],
  ///   an MMSI range outside 9 digits or holding an avoided MMSI, a non-finite or out-of-range
  ///   area, centre or fraction.
  explicit TrafficSim(const TrafficOptions& options);

  std::size_t size() const { return identities_.size(); }
  const TrafficOptions& options() const { return options_; }
  const TrafficIdentity& identity(std::size_t i) const { return identities_.at(i); }
  /// The state of vessel i at its last advance (t_s = 0 at the start).
  const TrafficKinematics& kinematics(std::size_t i) const { return vessels_.at(i).k; }

  /// Moves vessel i forward to t_s (scenario s); a t_s before its last time is ignored.
  const TrafficKinematics& advance(std::size_t i, double t_s);

  /// Vessel i's position report at t_s (advance(i, t_s) first), with the position converted
  /// to WGS84 by `frame` and the course and heading rotated to true north at the ship
  /// (LocalNedFrame::heading_at), as the leader does. Class A: ROT from the turn rate;
  /// class B: ROT n/a. motion_not_available: heading, SOG and COG n/a; COG n/a also below
  /// service::kCourseMinSpeedMps. Passes ais::encode() and ais::validate().
  ais::PositionFix position_fix(std::size_t i, double t_s, const ais::LocalNedFrame& frame,
                                std::uint64_t sequence_number, std::int64_t source_time_ns);

  /// Vessel i's AIS message 5 (class A) or 24 (class B). Passes ais::validate().
  ais::StaticVoyageData static_voyage_data(std::size_t i, std::uint64_t sequence_number,
                                           std::int64_t source_time_ns) const;

 private:
  /// A small deterministic generator (splitmix64), the same on every platform.
  struct Rng {
    std::uint64_t state = 0;
    std::uint64_t next();
    double uniform();                      ///< [0, 1)
    double uniform(double lo, double hi);  ///< [lo, hi)
  };
  struct Vessel {
    TrafficKinematics k;
    Rng rng;
    double turn_left_rad = 0.0;  ///< |angle| still to turn
    double next_turn_t_s = 0.0;
    double turn_rate_mag_radps = 0.0;  ///< |r| of its random turns
    bool returning = false;            ///< the turn under way is back from the edge
  };

  void start_turn(Vessel& v, double angle_rad, double rate_mag_radps);
  void check_edge(Vessel& v);

  TrafficOptions options_;
  std::vector<TrafficIdentity> identities_;
  std::vector<Vessel> vessels_;
};

/// True when index i of n is one of the floor(n f) picked, spread evenly over [0, n).
bool picked(std::size_t i, double fraction);

}  // namespace alongside::traffic
