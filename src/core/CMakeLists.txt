target_sources(sabat PRIVATE error.cpp time.cpp)
