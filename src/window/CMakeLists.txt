target_sources(sabat_window PRIVATE config.cpp risk.cpp window.cpp output.cpp)
