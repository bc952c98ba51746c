# sabat forecast (docs/forecast.md): campaign files, the fetch-window-ensemble
# chain and its folder in the library; the command (which also draws the
# plots with scripts/sabat-plot) in the executable.
target_sources(sabat_forecast PRIVATE campaign.cpp forecast.cpp)
target_sources(sabat_commands PRIVATE ${PROJECT_SOURCE_DIR}/src/cli/forecast_command.cpp)
target_compile_definitions(sabat_commands PRIVATE
  SABAT_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/sabat-plot")
