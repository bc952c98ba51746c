target_sources(sabat_io PRIVATE hdf5.cpp toml_reader.cpp key_table.cpp output_file.cpp
                             pending_files.cpp)
