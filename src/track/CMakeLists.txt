target_sources(sabat_track PRIVATE telemetry.cpp tracker.cpp twin.cpp terminate.cpp)
