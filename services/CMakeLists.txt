add_subdirectory(sim)
add_subdirectory(leader)
add_subdirectory(follower)
add_subdirectory(vessel)
