target_sources(sabat PRIVATE telemetry.cpp tracker.cpp twin.cpp terminate.cpp)
