<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Alongside QoS profiles (Fast DDS 2.9 XML), by role. Code names a profile, never a QoS number
  (style.md, "Middleware: profiles, RAII, quiet shutdown"). Loaded by alongside::dds::Participant
  (common/dds/runtime.h) from: the path given by the process (a profiles flag), else the
  environment variable FASTDDS_DEFAULT_PROFILES_FILE, else this file.

  Participant profiles (the domain id comes from code or the domain flag, not from here):
    alongside_participant        default transports: shared memory + UDPv4 (is_default_profile)
    alongside_participant_udp    UDPv4 only (no shared memory), e.g. for tests and packet capture
    alongside_participant_high_rate  shared memory with a 16384-message port queue and a 4 MiB
                                 segment (not 512 / 512 KiB) + UDPv4: alongside-record's
                                 default, and for publishers of thousands of samples/s

  DataWriter / DataReader profiles, one pair per topic role (<role>_writer, <role>_reader):
    position_report_*      PositionReport (leader, 10 Hz): BEST_EFFORT, VOLATILE, KEEP_LAST 1,
                           deadline 200 ms (both ends), liveliness AUTOMATIC lease 1 s,
                           lifespan 1 s (both ends; see "Lifespan" below)
    own_ship_state_*       OwnShipState (vessel, 50 Hz): same as position_report
    thrust_command_*       ThrustCommand (follower -> vessel): RELIABLE, VOLATILE, KEEP_LAST 1,
                           deadline 100 ms (both ends), liveliness AUTOMATIC lease 1 s,
                           writer heartbeat 50 ms (the 3 s default repairs too slowly)
    coordination_status_*  CoordinationStatus (follower -> all): RELIABLE, VOLATILE, KEEP_LAST 10
    static_voyage_data_*   StaticVoyageData (leader, on change): RELIABLE, TRANSIENT_LOCAL,
                           KEEP_LAST 1 (late joiners get the latest per ship)
    station_setpoint_*     StationSetpoint (operator -> follower): same as static_voyage_data
    ais_traffic_writer     PositionReport of AIS traffic (issue 6): as position_report_writer
                           but deadline 10 s, which the follower's reader (200 ms) does not match
    fleet_position_report_reader  PositionReport of every ship, for the monitor: deadline 10 s
    replay_thrust_command_writer, replay_coordination_status_writer  alongside-replay (issue
                           8): as the fleet's, KEEP_ALL (block, never overwrite unacknowledged)
    record_<topic>_reader  alongside-record (issue 8): every topic, no deadline, lease or
                           lifespan (match every writer, keep late samples), writers'
                           reliability and durability, KEEP_LAST 64 (PositionReport 16) per
                           instance
    ais_leader_position_report_reader  PositionReport of a leader known only through AIS
                           (issue 7: alongside-ais publishes on ais_traffic_writer), for the
                           follower's AIS leader link (its leader-link option): as
                           position_report_reader but deadline 12 s (matches the 10 s traffic
                           writer and the 200 ms fleet writer) and lifespan 10 s
  PositionReport and StaticVoyageData profiles keep one instance per MMSI, up to 20000 ships;
  OwnShipState, ThrustCommand, CoordinationStatus and StationSetpoint one per vessel, up to 1000
  (a follower of many pairs)
  (resourceLimitsQos; Fast DDS's default is 10).

  Fast DDS traps kept in mind (shared/spec/fastdds-notes.md): a deadline must be set on both
  ends or they do not match (a writer with the default infinite deadline does not match a reader
  requesting one); the DataReader default is BEST_EFFORT and the DataWriter default RELIABLE,
  so every profile here states reliability on both ends; the writer's liveliness lease must
  not exceed the reader's.

  Every period here is wall time, while the fleet may run on a scaled clock (the time-scale flag): at
  time scale 10 the 200 ms deadline is 2 scenario s (later than the follower's 1 s coast age),
  at time scale 1 it is 0.2 s, and below 0.5 the 10 Hz reports come further apart than it (the
  readers count misses between reports that are on time; the follower then ignores a miss
  until the report is 1.5 intervals overdue in scenario time).

  Lifespan (position_report only): 1 s of wall time, on the writer and the reader. Lifespan is
  not a requested/offered policy, so it never affects matching. Fast DDS 2.9 applies the
  reader's own lifespan (DataReaderImpl: a sample whose source timestamp + lifespan is already
  past on arrival is removed and never handed to the listener; queued ones expire on a timer)
  as well as the writer's. 1 s: a report that old is useless to the follower at time scale 1
  (past the follower coast age, it would not even end COASTING) and at higher scales it is older still
  in scenario time (10 s, the safe age, at scale 10); it equals the liveliness lease. It drops
  what a stalled process, a long-queued transport or a clock mix-up delivers late. Trap: the
  reader compares the writer's source timestamp (its host's wall clock) with its own, so hosts
  must keep their clocks within well under 1 s (NTP); a reader host running more than 1 s ahead
  of the leader's drops every report (the follower would go COASTING, then SAFE, visibly).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>alongside_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <!-- Shared memory for high sample rates (alongside_participant_high_rate): a listening
           port queue of 16384 messages and a 4 MiB segment. Fast DDS's defaults, 512 messages
           and 512 KiB, are 25 ms of a 20,000 samples/s stream at the receiver and about 2,600
           samples in flight at the sender: one scheduling hiccup of the receiving process and
           best-effort samples are lost (measured: tests/bench/record_bench.cc,
           docs/recording.md). -->
      <transport_descriptor>
        <transport_id>alongside_high_rate_shm</transport_id>
        <type>SHM</type>
        <segment_size>4194304</segment_size>
        <port_queue_capacity>16384</port_queue_capacity>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="alongside_participant" is_default_profile="true">
      <rtps>
        <name>alongside</name>
      </rtps>
    </participant>

    <!-- High sample rates (issue 8): alongside-record's default, and for a publisher of
         thousands of samples per second (alongside-traffic with thousands of ships): shared
         memory with a deep port queue and a large segment (alongside_high_rate_shm), and
         UDPv4, the default participant's transports otherwise. -->
    <participant profile_name="alongside_participant_high_rate">
      <rtps>
        <name>alongside_high_rate</name>
        <userTransports>
          <transport_id>alongside_high_rate_shm</transport_id>
          <transport_id>alongside_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <participant profile_name="alongside_participant_udp">
      <rtps>
        <name>alongside_udp</name>
        <userTransports>
          <transport_id>alongside_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- PositionReport, 10 Hz stream (writer) -->
    <data_writer profile_name="position_report_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per MMSI: AIS traffic (issue 6) puts thousands of ships on the
               topic; Fast DDS's default of 10 instances would make a writer fail from the 11th
               ship and a reader drop every ship after the first 10 it heard (perhaps the
               leader). 20000 as the monitor's max_vessels; memory grows on demand. -->
          <max_samples>20000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>250000000</nanosec></announcement_period>
        </liveliness>
        <lifespan><duration><sec>1</sec><nanosec>0</nanosec></duration></lifespan>
      </qos>
    </data_writer>

    <!-- PositionReport, 10 Hz stream (reader) -->
    <data_reader profile_name="position_report_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per MMSI: AIS traffic (issue 6) puts thousands of ships on the
               topic; Fast DDS's default of 10 instances would make a writer fail from the 11th
               ship and a reader drop every ship after the first 10 it heard (perhaps the
               leader). 20000 as the monitor's max_vessels; memory grows on demand. -->
          <max_samples>20000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
        <lifespan><duration><sec>1</sec><nanosec>0</nanosec></duration></lifespan>
      </qos>
    </data_reader>

    <!-- PositionReport of AIS traffic (alongside-traffic; an AIS gateway): every ship on the
         topic at AIS rates, so the offered deadline is 10 s (AIS reports every 2-10 s under
         way), not the fleet's 200 ms. That is on purpose incompatible with the follower's
         position_report_reader (requested 200 ms): a follower never receives traffic, and a
         200 ms deadline per traffic instance (thousands of misses per second) costs nothing. -->
    <data_writer profile_name="ais_traffic_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per MMSI: AIS traffic (issue 6) puts thousands of ships on the
               topic; Fast DDS's default of 10 instances would make a writer fail from the 11th
               ship and a reader drop every ship after the first 10 it heard (perhaps the
               leader). 20000 as the monitor's max_vessels; memory grows on demand. -->
          <max_samples>20000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>10</sec><nanosec>0</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>250000000</nanosec></announcement_period>
        </liveliness>
        <lifespan><duration><sec>1</sec><nanosec>0</nanosec></duration></lifespan>
      </qos>
    </data_writer>

    <!-- PositionReport of every ship, for the monitor (fleet list, console): requests 10 s, so
         it matches the fleet's writers (offered 200 ms) and the traffic's (offered 10 s); its
         deadline_missed counts a ship silent for 10 s, not every traffic report interval. -->
    <data_reader profile_name="fleet_position_report_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per MMSI: AIS traffic (issue 6) puts thousands of ships on the
               topic; Fast DDS's default of 10 instances would make a writer fail from the 11th
               ship and a reader drop every ship after the first 10 it heard (perhaps the
               leader). 20000 as the monitor's max_vessels; memory grows on demand. -->
          <max_samples>20000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>10</sec><nanosec>0</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
        <lifespan><duration><sec>1</sec><nanosec>0</nanosec></duration></lifespan>
      </qos>
    </data_reader>

    <!-- PositionReport of a leader known only through AIS (alongside-ais, issue 7), for the
         follower's AIS leader link (leader-link option 'ais'). AIS class A reports every 2-10 s
         under way (10 s at 0-14 kn), so the requested deadline is 12 s: one 10 s interval plus
         jitter. It matches
         the gateway's ais_traffic_writer (offered 10 s) as well as the fleet's
         position_report_writer (200 ms); a follower on it hears every ship on the topic and
         keeps its leader by MMSI (the others are counted, dropped). Lifespan 10 s (wall, from
         the writer's DDS write time, not source_time_ns): a sample is dropped by DDS only when
         the next AIS report should have come; the follower's own age checks (its coast and safe
         ages, which the AIS leader link sets for AIS rates) do the rest. -->
    <data_reader profile_name="ais_leader_position_report_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per MMSI, as position_report_reader -->
          <max_samples>20000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>12</sec><nanosec>0</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
        <lifespan><duration><sec>10</sec><nanosec>0</nanosec></duration></lifespan>
      </qos>
    </data_reader>

    <!-- OwnShipState, 10 Hz stream (writer) -->
    <data_writer profile_name="own_ship_state_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per vessel: a follower of many pairs (issue 10, its pairs option)
               writes commands and statuses for, and reads the states and setpoints of, up to
               1000 vessels (Fast DDS's default of 10 instances starved all but 10 pairs). -->
          <max_samples>1000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>250000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_writer>

    <!-- OwnShipState, 10 Hz stream (reader) -->
    <data_reader profile_name="own_ship_state_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per vessel: a follower of many pairs (issue 10, its pairs option)
               writes commands and statuses for, and reads the states and setpoints of, up to
               1000 vessels (Fast DDS's default of 10 instances starved all but 10 pairs). -->
          <max_samples>1000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <!-- ThrustCommand, commands at the control rate (writer) -->
    <data_writer profile_name="thrust_command_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per vessel: a follower of many pairs (issue 10, its pairs option)
               writes commands and statuses for, and reads the states and setpoints of, up to
               1000 vessels (Fast DDS's default of 10 instances starved all but 10 pairs). -->
          <max_samples>1000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>250000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>

    <!-- ThrustCommand, commands at the control rate (reader) -->
    <data_reader profile_name="thrust_command_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per vessel: a follower of many pairs (issue 10, its pairs option)
               writes commands and statuses for, and reads the states and setpoints of, up to
               1000 vessels (Fast DDS's default of 10 instances starved all but 10 pairs). -->
          <max_samples>1000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <!-- CoordinationStatus (writer) -->
    <data_writer profile_name="coordination_status_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per vessel: a follower of many pairs (issue 10, its pairs option)
               writes commands and statuses for, and reads the states and setpoints of, up to
               1000 vessels (Fast DDS's default of 10 instances starved all but 10 pairs). -->
          <max_samples>10000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>10</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>

    <!-- CoordinationStatus (reader) -->
    <data_reader profile_name="coordination_status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per vessel: a follower of many pairs (issue 10, its pairs option)
               writes commands and statuses for, and reads the states and setpoints of, up to
               1000 vessels (Fast DDS's default of 10 instances starved all but 10 pairs). -->
          <max_samples>10000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>10</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- StaticVoyageData, latest per ship for late joiners (writer) -->
    <data_writer profile_name="static_voyage_data_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per MMSI: AIS traffic (issue 6) puts thousands of ships on the
               topic; Fast DDS's default of 10 instances would make a writer fail from the 11th
               ship and a reader drop every ship after the first 10 it heard (perhaps the
               leader). 20000 as the monitor's max_vessels; memory grows on demand. -->
          <max_samples>20000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>

    <!-- StaticVoyageData, latest per ship for late joiners (reader) -->
    <data_reader profile_name="static_voyage_data_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per MMSI: AIS traffic (issue 6) puts thousands of ships on the
               topic; Fast DDS's default of 10 instances would make a writer fail from the 11th
               ship and a reader drop every ship after the first 10 it heard (perhaps the
               leader). 20000 as the monitor's max_vessels; memory grows on demand. -->
          <max_samples>20000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- StationSetpoint, latest per vessel for late joiners (writer) -->
    <data_writer profile_name="station_setpoint_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per vessel: a follower of many pairs (issue 10, its pairs option)
               writes commands and statuses for, and reads the states and setpoints of, up to
               1000 vessels (Fast DDS's default of 10 instances starved all but 10 pairs). -->
          <max_samples>1000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>

    <!-- StationSetpoint, latest per vessel for late joiners (reader) -->
    <data_reader profile_name="station_setpoint_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <!-- one instance per vessel: a follower of many pairs (issue 10, its pairs option)
               writes commands and statuses for, and reads the states and setpoints of, up to
               1000 vessels (Fast DDS's default of 10 instances starved all but 10 pairs). -->
          <max_samples>1000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- alongside-record (issue 8): one reader per topic that matches every writer of the topic
         and loses nothing it is handed. No deadline, liveliness lease or lifespan of its own
         (all infinite: a requested deadline or lease must not be shorter than the offered one,
         and a reader lifespan would drop late samples the log should keep); reliability as the
         topic's writers offer it (a RELIABLE reader would not match the BEST_EFFORT writers);
         TRANSIENT_LOCAL where the writers keep history, so a recorder that starts late still
         gets the latest StaticVoyageData and StationSetpoint; KEEP_LAST 64 per instance (16 for
         PositionReport's up to 20000 ships: Fast DDS wants max_samples >= max_instances x
         max_samples_per_instance) so a burst for one ship between two listener calls is kept
         (the listener takes at once). -->
    <!-- PositionReport of every ship, for the recorder -->
    <data_reader profile_name="record_position_report_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>320000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- OwnShipState, for the recorder -->
    <data_reader profile_name="record_own_ship_state_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- ThrustCommand, for the recorder -->
    <data_reader profile_name="record_thrust_command_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- CoordinationStatus, for the recorder -->
    <data_reader profile_name="record_coordination_status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- StaticVoyageData of every ship, for the recorder -->
    <data_reader profile_name="record_static_voyage_data_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>80000</max_samples>
          <max_instances>20000</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- StationSetpoint, for the recorder -->
    <data_reader profile_name="record_station_setpoint_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- alongside-replay (issue 8): the writers of the RELIABLE topics as the fleet's, but KEEP_ALL
         (the fleet's KEEP_LAST 1 drops a sample its reader has not acknowledged when the next
         is written; a replay at k times the recorded pace must block instead, so that a
         recorder of the replay gets every sample). Same reliability, durability, deadline and
         liveliness as the fleet's, so they match the same readers. -->
    <data_writer profile_name="replay_thrust_command_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>100000</max_samples>
          <max_instances>10</max_instances>
          <max_samples_per_instance>10000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec><nanosec>0</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>250000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_writer profile_name="replay_coordination_status_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>100000</max_samples>
          <max_instances>10</max_instances>
          <max_samples_per_instance>10000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec><nanosec>0</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
  </profiles>
</dds>
