# Interoperability checks against independent implementations (issue 8).
add_subdirectory(mcap)
