# Scale benchmarks (issue 10, docs/scale.md): the monitor with N vessels, discovery with P
# participants (simple discovery and the Discovery Server), the follower with K pairs.
foreach(part monitor discovery follower)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
