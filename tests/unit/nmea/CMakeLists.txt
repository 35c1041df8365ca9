alongside_add_gtest(nmea_test
  SOURCES aivdm_test.cc
  LIBS alongside::nmea
  LABELS unit)
alongside_add_gtest(nmea_ais_time_test
  SOURCES ais_time_test.cc
  LIBS alongside::nmea
  LABELS unit)

# Agreement with gpsd's decoder (issue 7): gpsdecode from Debian's gpsd-clients. Without it the
# test is still registered, and fails, so CI cannot pass by skipping it.
find_package(nlohmann_json REQUIRED)
find_program(ALONGSIDE_GPSDECODE gpsdecode)
if(ALONGSIDE_GPSDECODE AND EXISTS "${ALONGSIDE_GPSDECODE}")
  alongside_add_gtest(nmea_gpsdecode_agreement_test
    SOURCES gpsdecode_agreement_test.cc
    LIBS alongside::nmea nlohmann_json::nlohmann_json
    LABELS unit)
  target_compile_definitions(nmea_gpsdecode_agreement_test PRIVATE
    ALONGSIDE_GPSDECODE="${ALONGSIDE_GPSDECODE}")
else()
  add_test(NAME GpsdecodeAgreement.GpsdecodeMissing
    COMMAND sh -c "echo 'gpsdecode not found at configure time: install gpsd-clients (deploy/install-deps.sh) and re-run cmake' >&2; exit 1")
  set_tests_properties(GpsdecodeAgreement.GpsdecodeMissing PROPERTIES LABELS unit)
endif()
