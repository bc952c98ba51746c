# The library API (include/sabat/sabat.hpp): runs from a file or a configuration.
target_sources(sabat_api PRIVATE sabat.cpp)
