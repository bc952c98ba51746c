target_sources(sabat_flight PRIVATE config.cpp datasets.cpp dynamics.cpp events.cpp flight.cpp keys.cpp sounding_checks.cpp)
