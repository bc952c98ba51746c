target_sources(sabat PRIVATE hdf5.cpp toml_reader.cpp key_table.cpp flight_output.cpp export.cpp output_file.cpp
                             pending_files.cpp run_checks.cpp)
