# Unit tests mirror common/.
add_subdirectory(model)
add_subdirectory(control)
add_subdirectory(config)
add_subdirectory(sim)
add_subdirectory(manipulator)
