#pragma once
// A small RAII layer over the HDF5 C API for sabat's output files.
//
// The schema every writer follows (docs/output-*.md):
//  - every dataset of rank >= 1 names its dimensions; each name becomes an
//    HDF5 dimension scale in the dataset's group (netCDF-4 convention: a
//    scale without values is "a netCDF dimension but not a netCDF
//    variable"), so that each group opens in netCDF tools and in xarray
//    with the h5netcdf engine;
//  - every dataset carries CF-style "units" (UDUNITS spelling, "1" for
//    dimensionless) and "long_name" attributes;
//  - string attributes are scalar variable-length UTF-8 strings;
//  - objects carry no creation or modification times, so that the same run
//    gives the same bytes.
//
// An output file is built in memory (the HDF5 core driver, no backing store)
// and only commit() writes it, through io::AtomicOutput (output_file.hpp:
// "<name>.partial-<pid>" renamed over the target; symlinks followed, devices
// and FIFOs written through; removed on SIGINT/SIGTERM): an exception, a
// full disk or a failed run leaves no file under the target name and the old
// file intact, HDF5 itself never writes to the disk, and every HDF5
// identifier is closed on every path (the destructors). Writing is
// single-threaded.

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace sabat::io {

//! The root attribute `Conventions` of every sabat output file.
inline constexpr const char* kConventions = "CF-1.10";

//! The dimension names of a dataset, one per axis (outermost first).
using Dims = std::vector<std::string>;

class H5Group;

//! An HDF5 object handle (group or file) that datasets and attributes are written into.
class H5Location {
 public:
  //! 1-D dataset of doubles along dimension dims[0].
  void write(const std::string& name, const std::vector<double>& data, const std::string& units,
             const std::string& long_name, const Dims& dims) const;
  //! 2-D dataset (rows x cols, row-major data) along dims[0] x dims[1], optionally chunked +
  //! deflate-compressed.
  void write_2d(const std::string& name, const std::vector<double>& data, std::size_t rows,
                std::size_t cols, const std::string& units, const std::string& long_name,
                const Dims& dims, bool compress = false) const;
  void write(const std::string& name, const std::vector<std::int64_t>& data,
             const std::string& units, const std::string& long_name, const Dims& dims) const;
  //! 1-D dataset of variable-length UTF-8 strings (units "1").
  void write(const std::string& name, const std::vector<std::string>& data,
             const std::string& long_name, const Dims& dims) const;
  //! 1-D dataset that is also the dimension scale of its own name (a netCDF
  //! coordinate variable: other datasets of the group along `name` attach to it).
  void write_coordinate(const std::string& name, const std::vector<double>& data,
                        const std::string& units, const std::string& long_name) const;
  //! Integer coordinate variable (e.g. member ids, candidate indices).
  void write_int_coordinate(const std::string& name, const std::vector<std::int64_t>& data,
                            const std::string& units, const std::string& long_name) const;
  //! Dataset of doubles of any rank: `shape` (outermost first, row-major data) along `dims`,
  //! chunked + deflate-compressed when `compress`.
  void write_nd(const std::string& name, const std::vector<double>& data,
                const std::vector<std::size_t>& shape, const std::string& units,
                const std::string& long_name, const Dims& dims, bool compress = false) const;
  void write_nd(const std::string& name, const std::vector<std::int64_t>& data,
                const std::vector<std::size_t>& shape, const std::string& units,
                const std::string& long_name, const Dims& dims, bool compress = false) const;
  //! Variable-length UTF-8 strings of any rank (units "1").
  void write_nd(const std::string& name, const std::vector<std::string>& data,
                const std::vector<std::size_t>& shape, const std::string& long_name,
                const Dims& dims) const;
  //! A string attribute on the object `object` of this location (a dataset or group written
  //! before), e.g. CF standard_name, axis, coordinates.
  void attribute_of(const std::string& object, const std::string& name,
                    const std::string& value) const;
  //! Scalar dataset.
  void write_scalar(const std::string& name, double value, const std::string& units,
                    const std::string& long_name) const;

  void attribute(const std::string& name, const std::string& value) const;
  void attribute(const std::string& name, double value) const;
  void attribute(const std::string& name, std::int64_t value) const;
  //! 1-D string attribute (variable-length UTF-8).
  void attribute(const std::string& name, const std::vector<std::string>& values) const;

  H5Group group(const std::string& name) const;
  hid_t id() const { return id_; }

 protected:
  explicit H5Location(hid_t id) : id_(id) {}
  hid_t id_ = -1;
};

class H5Group : public H5Location {
 public:
  explicit H5Group(hid_t id) : H5Location(id) {}
  ~H5Group();
  H5Group(H5Group&& o) noexcept : H5Location(o.id_) { o.id_ = -1; }
  H5Group(const H5Group&) = delete;
  H5Group& operator=(const H5Group&) = delete;
  H5Group& operator=(H5Group&&) = delete;
};

//! An output file written atomically (see the file comment).
class H5OutputFile : public H5Location {
 public:
  //! Creates the file in memory. Throws RunError on failure.
  explicit H5OutputFile(std::filesystem::path target);
  ~H5OutputFile();
  H5OutputFile(const H5OutputFile&) = delete;
  H5OutputFile& operator=(const H5OutputFile&) = delete;

  //! Writes the file to "<target>.partial-<pid>" and renames it to the
  //! target. Throws RunError naming the file and the system's reason (e.g.
  //! "No space left on device") on failure, after removing the partial file.
  void commit();
  const std::filesystem::path& target() const { return target_; }

 private:
  std::filesystem::path target_;
};

//! Reading back in one call (tests): shorthands for H5InputFile(file).doubles(path) and
//! .string_attribute(object, name).
std::vector<double> read_double_dataset(const std::filesystem::path& file, const std::string& path);
std::string read_string_attribute(const std::filesystem::path& file, const std::string& object,
                                  const std::string& name);

//! A read-only HDF5 file, for the readers of sabat outputs (exports, checks).
//! Problems with the file (cannot be opened, not HDF5, a missing object, a
//! dataset of the wrong shape or type) throw InputError naming the file and
//! the object: the file is user input.
class H5InputFile {
 public:
  explicit H5InputFile(std::filesystem::path path);
  ~H5InputFile();
  H5InputFile(const H5InputFile&) = delete;
  H5InputFile& operator=(const H5InputFile&) = delete;

  const std::filesystem::path& path() const { return path_; }
  //! Whether the object (group or dataset, "a/b/c") exists; false for a missing parent.
  bool exists(const std::string& object) const;
  bool has_attribute(const std::string& object, const std::string& name) const;
  //! Whether the dataset is a dimension scale without values (a netCDF
  //! dimension that is not a variable).
  bool is_bare_dimension(const std::string& dataset) const;
  //! Whether the dataset is a dimension scale (a coordinate variable or a bare dimension).
  bool is_dimension_scale(const std::string& dataset) const;
  //! String attribute (fixed or variable length).
  std::string string_attribute(const std::string& object, const std::string& name) const;
  //! Numeric attribute (any integer or float type) as double.
  double numeric_attribute(const std::string& object, const std::string& name) const;
  //! Dimensions of a dataset (empty for a scalar).
  std::vector<std::size_t> shape(const std::string& dataset) const;
  //! Numeric dataset of any rank as doubles, row-major.
  std::vector<double> doubles(const std::string& dataset) const;
  //! 2-D numeric dataset, row-major; rows/cols receive its shape.
  std::vector<double> doubles_2d(const std::string& dataset, std::size_t& rows,
                                 std::size_t& cols) const;
  //! 1-D string dataset (fixed or variable length).
  std::vector<std::string> strings(const std::string& dataset) const;
  //! Names of the links in a group, in HDF5 name order.
  std::vector<std::string> children(const std::string& group) const;

 private:
  std::filesystem::path path_;
  hid_t id_ = -1;
};

}  // namespace sabat::io
