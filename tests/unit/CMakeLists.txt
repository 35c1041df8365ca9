# Unit tests mirror common/.
add_subdirectory(model)
add_subdirectory(control)
add_subdirectory(config)
add_subdirectory(sim)
add_subdirectory(manipulator)
add_subdirectory(ais)
add_subdirectory(dds)
add_subdirectory(dds_runtime)
