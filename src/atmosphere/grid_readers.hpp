#pragma once
// Internal: the readers of gridded weather files. Each feeds every field of
// one file into a GridDataset::Builder (grid_builder.hpp); GridDataset::load
// (grid_load.cpp) picks the reader by the file's first bytes. A new format's
// reader is declared here and defined in its own grid_<format>.cpp.

#include <string>

#include "grid_builder.hpp"

namespace sabat::atmosphere {

//! GRIB editions 1 and 2 through ecCodes (grid_grib.cpp); decoder_process:
//! decode in a child process (grib_child.hpp), so that a decoder crash is
//! an input error naming the file.
void read_grib_file(const std::string& file, GridDataset::Builder& b, bool decoder_process);

//! NetCDF (classic and netCDF-4) through netcdf-c (grid_netcdf.cpp).
void read_netcdf_file(const std::string& file, GridDataset::Builder& b);

}  // namespace sabat::atmosphere
