#pragma once
// alongside::dds adapter: copies every field between the generated DDS types of
// idl/alongside.idl (namespace alongside::dds, from "idl/alongside.h") and their plain
// mirrors in common/ais/messages.h (namespace alongside::ais). Nothing else: same names, same
// units, sentinels kept as sentinels. Validation and AIS -> SI conversion happen after this,
// in alongside::ais (validate(), decode()), so that code never sees a DDS type.
//
//   received sample:  ais::decode(dds::to_plain(msg))          -> Result<ais::PositionFix>
//   publishing:       dds::to_dds(ais::encode(fix).value())    -> dds::PositionReport
//
// Enums are copied by their numeric value, so an out-of-range value on the wire stays out of
// range and validate() rejects it. to_dds() truncates strings to their IDL bounds (the AIS
// lengths: call sign 7, name and destination 20 characters), as Fast DDS's fixed_string does;
// validate() rejects over-long strings first. OwnShipState is flat on the wire and keeps its
// position fields in a nested ais::PositionReport in the plain struct.

#include "common/ais/messages.h"
#include "idl/alongside.h"

namespace alongside::dds {

ais::PositionReport to_plain(const PositionReport& msg);
PositionReport to_dds(const ais::PositionReport& msg);

ais::StaticVoyageData to_plain(const StaticVoyageData& msg);
StaticVoyageData to_dds(const ais::StaticVoyageData& msg);

ais::OwnShipState to_plain(const OwnShipState& msg);
OwnShipState to_dds(const ais::OwnShipState& msg);

ais::ThrustCommand to_plain(const ThrustCommand& msg);
ThrustCommand to_dds(const ais::ThrustCommand& msg);

ais::StationSetpoint to_plain(const StationSetpoint& msg);
StationSetpoint to_dds(const ais::StationSetpoint& msg);

ais::CoordinationStatus to_plain(const CoordinationStatus& msg);
CoordinationStatus to_dds(const ais::CoordinationStatus& msg);

}  // namespace alongside::dds
