#include "common/record/foxglove.h"

#include <cmath>
#include <numbers>

namespace alongside::record {
namespace {

void set_time(std::int64_t t_ns, google::protobuf::Timestamp& ts) {
  constexpr std::int64_t kNsPerS = 1'000'000'000;
  std::int64_t s = t_ns / kNsPerS;
  std::int64_t ns = t_ns % kNsPerS;
  if (ns < 0) {  // Timestamp.nanos is in [0, 1e9): floor the seconds
    ns += kNsPerS;
    --s;
  }
  ts.set_seconds(s);
  ts.set_nanos(static_cast<std::int32_t>(ns));
}

void set_color(foxglove::Color& c, double r, double g, double b, double a) {
  c.set_r(r);
  c.set_g(g);
  c.set_b(b);
  c.set_a(a);
}

void role_color(SceneRole role, foxglove::Color& c, double alpha) {
  switch (role) {
    case SceneRole::kLeader:
      set_color(c, 0.12, 0.47, 0.71, alpha);
      return;
    case SceneRole::kVessel:
      set_color(c, 1.0, 0.50, 0.05, alpha);
      return;
    case SceneRole::kTraffic:
      set_color(c, 0.55, 0.55, 0.55, alpha);
      return;
  }
}

/// Pose at (x_enu, y_enu, z) rotated by yaw about +z.
void set_pose(foxglove::Pose& pose, double x, double y, double z, double yaw_rad) {
  pose.mutable_position()->set_x(x);
  pose.mutable_position()->set_y(y);
  pose.mutable_position()->set_z(z);
  pose.mutable_orientation()->set_x(0.0);
  pose.mutable_orientation()->set_y(0.0);
  pose.mutable_orientation()->set_z(std::sin(yaw_rad / 2.0));
  pose.mutable_orientation()->set_w(std::cos(yaw_rad / 2.0));
}

bool usable(double v) { return std::isfinite(v) && v > 0.0; }

void add_kv(foxglove::SceneEntity& e, std::string key, std::string value) {
  foxglove::KeyValuePair* kv = e.add_metadata();
  kv->set_key(std::move(key));
  kv->set_value(std::move(value));
}

}  // namespace

double enu_yaw_rad(double heading_rad) {
  double yaw = std::numbers::pi / 2.0 - heading_rad;
  yaw = std::remainder(yaw, 2.0 * std::numbers::pi);  // [-pi, pi]
  if (yaw <= -std::numbers::pi) yaw += 2.0 * std::numbers::pi;
  return yaw;
}

std::optional<foxglove::LocationFix> location_fix(double latitude_deg, double longitude_deg,
                                                  std::int64_t source_time_ns,
                                                  std::string_view frame_id) {
  // AIS n/a is 91 / 181, outside these ranges, so the range check covers it.
  if (!std::isfinite(latitude_deg) || !std::isfinite(longitude_deg) ||
      std::abs(latitude_deg) > 90.0 || std::abs(longitude_deg) > 180.0) {
    return std::nullopt;
  }
  foxglove::LocationFix fix;
  set_time(source_time_ns, *fix.mutable_timestamp());
  fix.set_frame_id(std::string(frame_id));
  fix.set_latitude(latitude_deg);
  fix.set_longitude(longitude_deg);
  fix.set_altitude(0.0);
  fix.set_position_covariance_type(foxglove::LocationFix::UNKNOWN);
  return fix;
}

std::string_view scene_role_name(SceneRole role) {
  switch (role) {
    case SceneRole::kLeader:
      return "leader";
    case SceneRole::kVessel:
      return "vessel";
    case SceneRole::kTraffic:
      return "traffic";
  }
  return "unknown";
}

foxglove::SceneUpdate scene_update(const std::vector<ScenePose>& poses) {
  foxglove::SceneUpdate update;
  for (const ScenePose& p : poses) {
    foxglove::SceneEntity& e = *update.add_entities();
    set_time(p.source_time_ns, *e.mutable_timestamp());
    e.set_frame_id(std::string(kSceneFrame));
    e.set_id("ship/" + std::to_string(p.mmsi));
    e.set_frame_locked(false);
    add_kv(e, "mmsi", std::to_string(p.mmsi));
    add_kv(e, "role", std::string(scene_role_name(p.role)));
    if (!p.name.empty()) add_kv(e, "name", p.name);

    const bool heading_known = std::isfinite(p.heading_rad);
    const double heading = heading_known ? p.heading_rad : 0.0;  // n/a: drawn north-up
    const double yaw = enu_yaw_rad(heading);

    const double length = usable(p.length_m) ? p.length_m : kDefaultLengthM;
    const double beam = usable(p.beam_m) ? p.beam_m : kDefaultBeamM;
    // Hull centre relative to the antenna in the body frame (x forward, y starboard):
    // the bow is to_bow ahead of the antenna, the centre length/2 behind the bow; the port side
    // is to_port to port of the antenna, the centre beam/2 to starboard of it.
    const double fwd_m =
        (usable(p.to_bow_m) && p.to_bow_m <= length) ? p.to_bow_m - length / 2.0 : 0.0;
    const double stbd_m =
        (usable(p.to_port_m) && p.to_port_m <= beam) ? beam / 2.0 - p.to_port_m : 0.0;
    // Body -> NED by the compass heading, then NED -> ENU (x east, y north).
    const double d_north = std::cos(heading) * fwd_m - std::sin(heading) * stbd_m;
    const double d_east = std::sin(heading) * fwd_m + std::cos(heading) * stbd_m;
    const double x_enu = p.east_m;
    const double y_enu = p.north_m;

    foxglove::CubePrimitive& hull = *e.add_cubes();
    set_pose(*hull.mutable_pose(), x_enu + d_east, y_enu + d_north, kHullHeightM / 2.0, yaw);
    hull.mutable_size()->set_x(length);  // along the bow (yaw direction)
    hull.mutable_size()->set_y(beam);
    hull.mutable_size()->set_z(kHullHeightM);
    role_color(p.role, *hull.mutable_color(), 0.8);

    if (heading_known) {
      foxglove::ArrowPrimitive& arrow = *e.add_arrows();
      set_pose(*arrow.mutable_pose(), x_enu, y_enu, kHullHeightM + 0.5, yaw);
      arrow.set_shaft_length(0.75 * length);
      arrow.set_shaft_diameter(0.05 * beam + 0.5);
      arrow.set_head_length(0.25 * length);
      arrow.set_head_diameter(0.15 * beam + 1.0);
      role_color(p.role, *arrow.mutable_color(), 1.0);
    }

    foxglove::TextPrimitive& label = *e.add_texts();
    set_pose(*label.mutable_pose(), x_enu, y_enu, kHullHeightM + 8.0, 0.0);
    label.set_billboard(true);
    label.set_font_size(14.0);
    label.set_scale_invariant(true);  // font_size in screen pixels
    set_color(*label.mutable_color(), 1.0, 1.0, 1.0, 1.0);
    std::string text =
        p.name.empty() ? std::to_string(p.mmsi) : p.name + " (" + std::to_string(p.mmsi) + ")";
    if (!heading_known) text += " heading n/a";
    label.set_text(std::move(text));
  }
  return update;
}

}  // namespace alongside::record
