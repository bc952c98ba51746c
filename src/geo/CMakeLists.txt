target_sources(sabat PRIVATE gshhg.cpp polygon.cpp)
