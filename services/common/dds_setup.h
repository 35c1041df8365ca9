#pragma once
// The DDS start every fleet process (alongside-leader, -vessel, -follower, -monitor) makes from
// its fleet options: participant options (domain, --profiles, fallback profiles file, fault
// profile) and the profiles file they select, or the "dds start failed" error (exit kBadInput).
// Header-only so that services/common's library stays free of DDS (the launcher links it).

#include <spdlog/spdlog.h>

#include <optional>
#include <string>

#include "common/dds/runtime.h"
#include "services/common/fleet.h"

namespace alongside::service {

struct DdsSetup {
  dds::ParticipantOptions options;
  std::string profiles_file;  ///< the profiles file the options select (resolve_profiles_file)
};

/// @return the set-up, or nullopt after logging "dds start failed: ..." naming what failed.
inline std::optional<DdsSetup> dds_setup(const FleetOptions& fleet,
                                         const std::string& fallback_profiles_file) {
  DdsSetup s;
  s.options.domain_id = fleet.domain;
  s.options.profiles_file = fleet.profiles;
  s.options.fallback_profiles_file = fallback_profiles_file;
  s.options.fault_profile = fleet.fault_profile;
  s.options.security_dir = fleet.security_dir;
  s.options.identity = fleet.identity;
  s.options.insecure = fleet.insecure;
  log_security_mode(fleet);
  try {
    s.profiles_file = dds::resolve_profiles_file(s.options);
  } catch (const dds::DdsError& e) {
    spdlog::error("dds start failed: {}", e.what());
    return std::nullopt;
  }
  return s;
}

}  // namespace alongside::service
