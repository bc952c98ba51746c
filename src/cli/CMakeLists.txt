target_sources(sabat_cli PRIVATE main.cpp common.cpp fly_command.cpp ensemble_command.cpp export_command.cpp window_command.cpp)
