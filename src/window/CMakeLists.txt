target_sources(sabat_window PRIVATE config.cpp keys.cpp risk.cpp window.cpp output.cpp importance.cpp)
