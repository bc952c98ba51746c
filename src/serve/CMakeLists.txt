# `sabat serve` (include/sabat/serve/, docs/serve.md): the HTTP server, the
# Tawhiri-compatible endpoint and the result views, in a library of their
# own so that only the executable (and the serve tests) link cpp-httplib
# (Debian libcpp-httplib-dev, found through its pkg-config file).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The top layer of the library (docs/architecture.md), outside sabat::sabat.
sabat_layer(serve OUTSIDE LINKS api outputs)
target_sources(sabat_serve PRIVATE server.cpp tawhiri.cpp)
target_link_libraries(sabat_serve PRIVATE PkgConfig::CPPHTTPLIB)
# The command (src/cli/serve_command.cpp) and the library in the executable.
target_sources(sabat_commands PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/serve_command.cpp)
target_link_libraries(sabat_commands PUBLIC sabat_serve)
# The page's folder in the source tree (served unless --web names another).
target_compile_definitions(sabat_serve PRIVATE SABAT_SERVE_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")
