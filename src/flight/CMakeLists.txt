target_sources(sabat PRIVATE config.cpp flight.cpp)
