target_sources(sabat_geo PRIVATE geodesy.cpp gshhg.cpp polygon.cpp)
