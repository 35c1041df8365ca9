# alongside::security (issue 9): the start-up checks of a fleet process's DDS Security files
# (identity.h, OpenSSL), before Fast DDS's builtin plugins get them. docs/security.md.
find_package(OpenSSL REQUIRED)
find_package(tinyxml2 REQUIRED)  # the signed governance and permissions XML (Fast DDS uses it too)
add_library(alongside_security
  identity.cc
)
add_library(alongside::security ALIAS alongside_security)
target_include_directories(alongside_security PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(alongside_security PRIVATE OpenSSL::Crypto tinyxml2::tinyxml2)
alongside_target_options(alongside_security)
