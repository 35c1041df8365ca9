# alongside::monitor_core (services/monitor): leader pose at a state's time, formation error and
# statistics, per-topic counts, bursts, unexpected MMSIs, second follower, alarms, JSON line;
# the fleet table, link rows, the alarm book (hold, acknowledgement), CPA/TCPA and the console's
# hello / state / fleet JSON.
alongside_add_gtest(monitor_core_test
  SOURCES monitor_core_test.cc console_core_test.cc alarm_book_test.cc cpa_test.cc
          web_json_test.cc
  LIBS alongside::monitor_core nlohmann_json::nlohmann_json
  LABELS unit)

# alongside::operator_command (services/monitor): the console's command and ack bodies, the
# StationSetpoint they make, the operator token and the Authorization check.
alongside_add_gtest(operator_command_test
  SOURCES operator_command_test.cc
  LIBS alongside::operator_command
  LABELS unit)
