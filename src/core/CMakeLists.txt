target_sources(sabat_core PRIVATE error.cpp keys.cpp time.cpp)
