# alongside::report_core (services/report): runs and phases of a synthetic voyage, the Table 3.4
# figures, settling time, thrust, saturation, link and mode figures; markdown and JSON parse back;
# gnuplot figures written (PNG signature, SVG parses as XML with tinyxml2, Debian's
# libtinyxml2-dev, which Fast DDS needs too).
find_package(tinyxml2 CONFIG REQUIRED)
alongside_add_gtest(report_core_test
  SOURCES report_core_test.cc report_render_test.cc
  LIBS alongside::report_core nlohmann_json::nlohmann_json tinyxml2::tinyxml2
  LABELS unit)

# alongside-report end to end on an MCAP log written in the test (mcap::Writer + the topic
# codecs): outputs, CSV, exit codes. Only where the tool is built (it needs alongside::mcap).
if(TARGET alongside-report)
  alongside_add_gtest(report_cli_test
    SOURCES report_cli_test.cc
    LIBS alongside::record alongside::mcap alongside::dds nlohmann_json::nlohmann_json
    LABELS unit)
  target_compile_definitions(report_cli_test PRIVATE
    ALONGSIDE_REPORT_BINARY="$<TARGET_FILE:alongside-report>")
  add_dependencies(report_cli_test alongside-report)
endif()
