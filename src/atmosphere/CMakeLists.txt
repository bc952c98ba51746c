# Sources of the atmosphere area.
target_sources(sabat_atmosphere PRIVATE us76.cpp readers.cpp profile.cpp blend.cpp grid_builder.cpp grid_load.cpp grid_window.cpp grid_atmosphere.cpp grid_grib.cpp grib_child.cpp grid_netcdf.cpp station.cpp)
