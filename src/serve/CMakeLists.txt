# `sabat serve` (include/sabat/serve/, docs/serve.md): the HTTP server, the
# Tawhiri-compatible endpoint and the result views, in a library of their
# own so that only the executable (and the serve tests) link cpp-httplib
# (Debian libcpp-httplib-dev, found through its pkg-config file).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(sabat_serve STATIC server.cpp tawhiri.cpp results.cpp)
add_library(sabat::serve ALIAS sabat_serve)
target_link_libraries(sabat_serve PUBLIC sabat::sabat PRIVATE PkgConfig::CPPHTTPLIB)
target_compile_options(sabat_serve PRIVATE ${SABAT_WARNINGS} ${SABAT_MATH_FLAGS})
# The command (src/cli/serve_command.cpp) and the library in the executable.
target_sources(sabat_commands PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/serve_command.cpp)
target_link_libraries(sabat_commands PUBLIC sabat_serve)
# The page's folder in the source tree (served unless --web names another).
target_compile_definitions(sabat_serve PRIVATE SABAT_SERVE_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")
