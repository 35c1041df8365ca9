<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Discovery variants for alongside_discovery_bench (participant profiles only). The bench hands
  this file to the probes as FASTRTPS_DEFAULT_PROFILES_FILE, which Fast DDS loads before the
  repository's deploy/qos/alongside_profiles.xml (the writer and reader profiles stay there).
  Use: the bench's extra-profiles option with this file and its participant-profile option
  with one of the names below (see README.md in this folder).

  Fast DDS 2.9 defaults (alongside_participant): 5 initial announcements 100 ms apart, then one
  every 3 s (leaseAnnouncement), lease 20 s (leaseDuration).

    discovery_small_fleet     10 initial announcements 100 ms apart, then one every 1 s, lease 10 s:
                              a late or lost announcement is repaired within 1 s instead of 3 s,
                              and a participant that vanished without saying so is dropped after
                              10 s instead of 20 s.
    discovery_one_announcement  1 initial announcement: how much the initial burst matters.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="discovery_small_fleet">
      <rtps>
        <name>alongside</name>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <participant profile_name="discovery_one_announcement">
      <rtps>
        <name>alongside</name>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>1</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
