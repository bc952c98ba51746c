target_sources(sabat PRIVATE telemetry.cpp)
