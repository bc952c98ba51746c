target_sources(sabat PRIVATE config.cpp risk.cpp window.cpp output.cpp)
