# alongside-sim: runs a scenario in one process as fast as it can (no DDS).
add_executable(alongside-sim main.cc plot.cc compare.cc study.cc degradation.cc)
target_link_libraries(alongside-sim PRIVATE alongside::sim alongside::config alongside::gnuplot spdlog::spdlog
                                            CLI11::CLI11)
alongside_target_options(alongside-sim)
install(TARGETS alongside-sim RUNTIME DESTINATION bin)
