target_sources(sabat PRIVATE config.cpp keys.cpp risk.cpp window.cpp output.cpp)
