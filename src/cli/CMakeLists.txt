target_sources(sabat_cli PRIVATE main.cpp)
