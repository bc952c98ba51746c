target_sources(sabat_commands PRIVATE main.cpp common.cpp fly_command.cpp ensemble_command.cpp export_command.cpp window_command.cpp
                             fetch_command.cpp track_command.cpp)
