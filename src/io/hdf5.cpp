#include "sabat/io/hdf5.hpp"

#include <unistd.h>

#include <atomic>
#include <system_error>

#include <fmt/format.h>

#include <hdf5_hl.h>

#include "sabat/core/error.hpp"
#include "sabat/io/output_file.hpp"

namespace sabat::io {

namespace {

void check(herr_t status, const std::string& what) {
  if (status < 0) throw RunError(fmt::format("HDF5: {} failed", what));
}
hid_t check_id(hid_t id, const std::string& what) {
  if (id < 0) throw RunError(fmt::format("HDF5: {} failed", what));
  return id;
}

// Closes an hid_t with the given function at scope exit.
struct Closer {
  hid_t id;
  herr_t (*fn)(hid_t);
  ~Closer() {
    if (id >= 0) fn(id);
  }
};

// Object creation property lists with time tracking off (same run, same bytes).
hid_t creation_plist(hid_t cls) {
  const hid_t pl = check_id(H5Pcreate(cls), "H5Pcreate");
  if (H5Pset_obj_track_times(pl, false) < 0) {
    H5Pclose(pl);
    throw RunError("HDF5: H5Pset_obj_track_times failed");
  }
  return pl;
}

// A variable-length UTF-8 string type (caller closes).
hid_t vlen_string_type() {
  const hid_t type = check_id(H5Tcopy(H5T_C_S1), "H5Tcopy");
  Closer ct{type, H5Tclose};
  check(H5Tset_size(type, H5T_VARIABLE), "H5Tset_size");
  check(H5Tset_cset(type, H5T_CSET_UTF8), "H5Tset_cset");
  ct.id = -1;
  return type;
}

void string_attribute(hid_t obj, const std::string& name, const std::string& value) {
  const hid_t type = vlen_string_type();
  Closer ct{type, H5Tclose};
  const hid_t space = check_id(H5Screate(H5S_SCALAR), "H5Screate");
  Closer cs{space, H5Sclose};
  if (H5Aexists(obj, name.c_str()) > 0) check(H5Adelete(obj, name.c_str()), "H5Adelete " + name);
  const hid_t attr = check_id(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                              "creating attribute " + name);
  Closer ca{attr, H5Aclose};
  const char* data = value.c_str();
  check(H5Awrite(attr, type, &data), "writing attribute " + name);
}

void string_array_attribute(hid_t obj, const std::string& name,
                            const std::vector<std::string>& values) {
  const hid_t type = vlen_string_type();
  Closer ct{type, H5Tclose};
  const hsize_t dims[1] = {values.size()};
  const hid_t space = check_id(H5Screate_simple(1, dims, nullptr), "H5Screate_simple");
  Closer cs{space, H5Sclose};
  if (H5Aexists(obj, name.c_str()) > 0) check(H5Adelete(obj, name.c_str()), "H5Adelete " + name);
  const hid_t attr = check_id(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                              "creating attribute " + name);
  Closer ca{attr, H5Aclose};
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  if (!values.empty()) check(H5Awrite(attr, type, ptrs.data()), "writing attribute " + name);
}

template <typename T>
void numeric_attribute(hid_t obj, const std::string& name, hid_t mem_type, hid_t file_type,
                       T value) {
  const hid_t space = check_id(H5Screate(H5S_SCALAR), "H5Screate");
  Closer cs{space, H5Sclose};
  if (H5Aexists(obj, name.c_str()) > 0) check(H5Adelete(obj, name.c_str()), "H5Adelete " + name);
  const hid_t attr =
      check_id(H5Acreate2(obj, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT),
               "creating attribute " + name);
  Closer ca{attr, H5Aclose};
  check(H5Awrite(attr, mem_type, &value), "writing attribute " + name);
}

hid_t make_dataset(hid_t loc, const std::string& name, hid_t file_type, int rank,
                   const hsize_t* dims, bool compress) {
  if (rank > 3) throw RunError(fmt::format("HDF5: dataset {} has rank {} (at most 3)", name, rank));
  const hid_t space = rank == 0
                          ? check_id(H5Screate(H5S_SCALAR), "H5Screate")
                          : check_id(H5Screate_simple(rank, dims, nullptr), "H5Screate_simple");
  Closer cs{space, H5Sclose};
  const hid_t dcpl = creation_plist(H5P_DATASET_CREATE);
  Closer cp{dcpl, H5Pclose};
  bool nonempty = rank > 0;
  for (int i = 0; i < rank; ++i) nonempty = nonempty && dims[i] > 0;
  if (compress && nonempty) {
    // Chunks of whole inner rows, at most 64 Ki values (or one inner row).
    hsize_t chunk[3] = {dims[0], rank > 1 ? dims[1] : 1, rank > 2 ? dims[2] : 1};
    hsize_t inner = 1;
    for (int i = 1; i < rank; ++i) inner *= dims[i];
    chunk[0] = std::min<hsize_t>(dims[0], std::max<hsize_t>(1, 65536 / inner));
    check(H5Pset_chunk(dcpl, rank, chunk), "H5Pset_chunk");
    check(H5Pset_shuffle(dcpl), "H5Pset_shuffle");
    check(H5Pset_deflate(dcpl, 4), "H5Pset_deflate");
  }
  return check_id(H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                  "creating dataset " + name);
}

// The netCDF-4 marker of a dimension scale that is not also a variable.
constexpr const char* kNotAVariable = "This is a netCDF dimension but not a netCDF variable.";

// The dimension scale `name` of the group `loc`, of length n: opened when it
// exists (its length must be n), else created without values (caller closes).
hid_t dimension_scale(hid_t loc, const std::string& name, hsize_t n) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0) {
    const hid_t ds =
        check_id(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "opening dimension " + name);
    Closer cd{ds, H5Dclose};
    if (H5DSis_scale(ds) <= 0)
      throw RunError(fmt::format("HDF5: '{}' is a dataset, not a dimension", name));
    const hid_t space = check_id(H5Dget_space(ds), "H5Dget_space");
    Closer cs{space, H5Sclose};
    hsize_t len = 0;
    if (H5Sget_simple_extent_ndims(space) != 1 ||
        H5Sget_simple_extent_dims(space, &len, nullptr) < 0 || len != n)
      throw RunError(
          fmt::format("HDF5: dimension '{}' has length {}, a dataset needs {}", name, len, n));
    cd.id = -1;
    return ds;
  }
  const hid_t ds = make_dataset(loc, name, H5T_IEEE_F32LE, 1, &n, false);
  Closer cd{ds, H5Dclose};
  check(H5DSset_scale(ds, fmt::format("{}{:10d}", kNotAVariable, n).c_str()),
        "H5DSset_scale " + name);
  cd.id = -1;
  return ds;
}

// Attaches the named dimensions (created on first use) to the axes of ds.
void attach_dimensions(hid_t loc, hid_t ds, const std::string& name, int rank, const hsize_t* shape,
                       const Dims& dims) {
  if (dims.size() != static_cast<std::size_t>(rank))
    throw RunError(fmt::format("HDF5: dataset {} has rank {} but {} dimension names", name, rank,
                               dims.size()));
  for (int i = 0; i < rank; ++i) {
    const hid_t scale = dimension_scale(loc, dims[static_cast<std::size_t>(i)], shape[i]);
    Closer cs{scale, H5Dclose};
    check(H5DSattach_scale(ds, scale, static_cast<unsigned>(i)),
          fmt::format("attaching dimension {} to {}", dims[static_cast<std::size_t>(i)], name));
  }
}

// One numeric dataset of `rank` dimensions with its units, long name and dimensions.
void write_numeric(hid_t loc, const std::string& name, const void* data, std::size_t n,
                   hid_t file_type, hid_t mem_type, int rank, const hsize_t* shape, bool compress,
                   const std::string& units, const std::string& long_name, const Dims& dims) {
  const hid_t ds = make_dataset(loc, name, file_type, rank, shape, compress);
  Closer cd{ds, H5Dclose};
  if (n > 0) check(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "writing " + name);
  string_attribute(ds, "units", units);
  string_attribute(ds, "long_name", long_name);
  attach_dimensions(loc, ds, name, rank, shape, dims);
}

}  // namespace

void H5Location::write(const std::string& name, const std::vector<double>& data,
                       const std::string& units, const std::string& long_name,
                       const Dims& dims) const {
  const hsize_t shape[1] = {data.size()};
  write_numeric(id_, name, data.data(), data.size(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, shape,
                data.size() > 4096, units, long_name, dims);
}

void H5Location::write_2d(const std::string& name, const std::vector<double>& data,
                          std::size_t rows, std::size_t cols, const std::string& units,
                          const std::string& long_name, const Dims& dims, bool compress) const {
  if (data.size() != rows * cols)
    throw RunError(fmt::format("HDF5: dataset {} has {} values, expected {} x {}", name,
                               data.size(), rows, cols));
  const hsize_t shape[2] = {rows, cols};
  write_numeric(id_, name, data.data(), data.size(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, shape,
                compress, units, long_name, dims);
}

void H5Location::write(const std::string& name, const std::vector<std::int64_t>& data,
                       const std::string& units, const std::string& long_name,
                       const Dims& dims) const {
  const hsize_t shape[1] = {data.size()};
  write_numeric(id_, name, data.data(), data.size(), H5T_STD_I64LE, H5T_NATIVE_INT64, 1, shape,
                data.size() > 4096, units, long_name, dims);
}

void H5Location::write(const std::string& name, const std::vector<std::string>& data,
                       const std::string& long_name, const Dims& dims) const {
  const hid_t type = vlen_string_type();
  Closer ct{type, H5Tclose};
  const hsize_t shape[1] = {data.size()};
  const hid_t ds = make_dataset(id_, name, type, 1, shape, false);
  Closer cd{ds, H5Dclose};
  std::vector<const char*> ptrs;
  ptrs.reserve(data.size());
  for (const auto& s : data) ptrs.push_back(s.c_str());
  if (!data.empty())
    check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "writing " + name);
  string_attribute(ds, "units", "1");
  string_attribute(ds, "long_name", long_name);
  attach_dimensions(id_, ds, name, 1, shape, dims);
}

namespace {
//! A one-dimensional dataset made a dimension scale, with its units and
//! long_name: the coordinate variable of both element types.
void write_scale(hid_t where, const std::string& name, const void* data, std::size_t n,
                 hid_t file_type, hid_t mem_type, const std::string& units,
                 const std::string& long_name) {
  const hsize_t shape[1] = {n};
  const hid_t ds = make_dataset(where, name, file_type, 1, shape, n > 4096);
  Closer cd{ds, H5Dclose};
  if (n) check(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "writing " + name);
  check(H5DSset_scale(ds, name.c_str()), "H5DSset_scale " + name);
  string_attribute(ds, "units", units);
  string_attribute(ds, "long_name", long_name);
}
}  // namespace

void H5Location::write_coordinate(const std::string& name, const std::vector<double>& data,
                                  const std::string& units, const std::string& long_name) const {
  write_scale(id_, name, data.data(), data.size(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, units,
              long_name);
}

void H5Location::write_int_coordinate(const std::string& name,
                                      const std::vector<std::int64_t>& data,
                                      const std::string& units,
                                      const std::string& long_name) const {
  write_scale(id_, name, data.data(), data.size(), H5T_STD_I64LE, H5T_NATIVE_INT64, units,
              long_name);
}

namespace {
std::vector<hsize_t> checked_shape(const std::string& name, std::size_t n,
                                   const std::vector<std::size_t>& shape) {
  std::size_t total = 1;
  for (std::size_t d : shape) total *= d;
  if (total != n || shape.empty())
    throw RunError(fmt::format("HDF5: dataset {} has {} values, its shape holds {}", name, n,
                               shape.empty() ? 0 : total));
  return {shape.begin(), shape.end()};
}
}  // namespace

void H5Location::write_nd(const std::string& name, const std::vector<double>& data,
                          const std::vector<std::size_t>& shape, const std::string& units,
                          const std::string& long_name, const Dims& dims, bool compress) const {
  const std::vector<hsize_t> sh = checked_shape(name, data.size(), shape);
  write_numeric(id_, name, data.data(), data.size(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                static_cast<int>(sh.size()), sh.data(), compress, units, long_name, dims);
}

void H5Location::write_nd(const std::string& name, const std::vector<std::int64_t>& data,
                          const std::vector<std::size_t>& shape, const std::string& units,
                          const std::string& long_name, const Dims& dims, bool compress) const {
  const std::vector<hsize_t> sh = checked_shape(name, data.size(), shape);
  write_numeric(id_, name, data.data(), data.size(), H5T_STD_I64LE, H5T_NATIVE_INT64,
                static_cast<int>(sh.size()), sh.data(), compress, units, long_name, dims);
}

void H5Location::write_nd(const std::string& name, const std::vector<std::string>& data,
                          const std::vector<std::size_t>& shape, const std::string& long_name,
                          const Dims& dims) const {
  const std::vector<hsize_t> sh = checked_shape(name, data.size(), shape);
  const hid_t type = vlen_string_type();
  Closer ct{type, H5Tclose};
  const int rank = static_cast<int>(sh.size());
  const hid_t ds = make_dataset(id_, name, type, rank, sh.data(), false);
  Closer cd{ds, H5Dclose};
  std::vector<const char*> ptrs;
  ptrs.reserve(data.size());
  for (const auto& s : data) ptrs.push_back(s.c_str());
  if (!data.empty())
    check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "writing " + name);
  string_attribute(ds, "units", "1");
  string_attribute(ds, "long_name", long_name);
  attach_dimensions(id_, ds, name, rank, sh.data(), dims);
}

void H5Location::attribute_of(const std::string& object, const std::string& name,
                              const std::string& value) const {
  const hid_t o = check_id(H5Oopen(id_, object.c_str(), H5P_DEFAULT), "opening " + object);
  Closer co{o, H5Oclose};
  string_attribute(o, name, value);
}

void H5Location::write_scalar(const std::string& name, double value, const std::string& units,
                              const std::string& long_name) const {
  const hid_t ds = make_dataset(id_, name, H5T_IEEE_F64LE, 0, nullptr, false);
  Closer cd{ds, H5Dclose};
  check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value), "writing " + name);
  string_attribute(ds, "units", units);
  string_attribute(ds, "long_name", long_name);
}

void H5Location::attribute(const std::string& name, const std::string& value) const {
  string_attribute(id_, name, value);
}
void H5Location::attribute(const std::string& name, double value) const {
  numeric_attribute(id_, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, value);
}
void H5Location::attribute(const std::string& name, std::int64_t value) const {
  numeric_attribute(id_, name, H5T_NATIVE_INT64, H5T_STD_I64LE, value);
}
void H5Location::attribute(const std::string& name, const std::vector<std::string>& values) const {
  string_array_attribute(id_, name, values);
}

H5Group H5Location::group(const std::string& name) const {
  hid_t g = -1;
  if (H5Lexists(id_, name.c_str(), H5P_DEFAULT) > 0) {
    g = H5Gopen2(id_, name.c_str(), H5P_DEFAULT);
  } else {
    const hid_t gcpl = creation_plist(H5P_GROUP_CREATE);
    Closer cp{gcpl, H5Pclose};
    g = H5Gcreate2(id_, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  }
  return H5Group(check_id(g, "creating group " + name));
}

H5Group::~H5Group() {
  if (id_ >= 0) H5Gclose(id_);
}

H5OutputFile::H5OutputFile(std::filesystem::path target)
    : H5Location(-1), target_(std::move(target)) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);         // errors become exceptions, not stderr dumps
  const hid_t fcpl = creation_plist(H5P_FILE_CREATE);  // the root group's times
  Closer cc{fcpl, H5Pclose};
  const hid_t fapl = check_id(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate");
  Closer ca{fapl, H5Pclose};
  // In memory, grown 1 MiB at a time, never written by HDF5 itself (commit writes the image).
  check(H5Pset_fapl_core(fapl, std::size_t{1} << 20, false), "H5Pset_fapl_core");
  // Closing the file closes every object still open in it.
  check(H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG), "H5Pset_fclose_degree");
  // The name only identifies the in-memory file, but HDF5 first opens an
  // existing file of that name (to see whether it is already open): a name
  // no file has keeps it from reading the old target, or blocking on a FIFO.
  static std::atomic<long> counter{0};
  const std::string name =
      fmt::format("{}.in-memory-{}-{}", target_.string(), static_cast<long>(::getpid()), counter++);
  id_ = H5Fcreate(name.c_str(), H5F_ACC_TRUNC, fcpl, fapl);
  if (id_ < 0)
    throw RunError(
        fmt::format("HDF5: cannot create the in-memory file for '{}'", target_.string()));
}

H5OutputFile::~H5OutputFile() {
  if (id_ >= 0) H5Fclose(id_);
}

void H5OutputFile::commit() {
  if (H5Fflush(id_, H5F_SCOPE_GLOBAL) < 0)
    throw RunError(fmt::format("HDF5: cannot finish '{}'", target_.string()));
  const ssize_t size = H5Fget_file_image(id_, nullptr, 0);
  if (size < 0) throw RunError(fmt::format("HDF5: cannot finish '{}'", target_.string()));
  std::string image(static_cast<std::size_t>(size), '\0');
  if (H5Fget_file_image(id_, image.data(), image.size()) != size)
    throw RunError(fmt::format("HDF5: cannot finish '{}'", target_.string()));
  const herr_t closed = H5Fclose(id_);
  id_ = -1;
  if (closed < 0) throw RunError(fmt::format("HDF5: closing '{}' failed", target_.string()));
  write_output_text(target_, image);
}

std::vector<double> read_double_dataset(const std::filesystem::path& file,
                                        const std::string& path) {
  return H5InputFile(file).doubles(path);
}

std::string read_string_attribute(const std::filesystem::path& file, const std::string& object,
                                  const std::string& name) {
  return H5InputFile(file).string_attribute(object, name);
}

namespace {

[[noreturn]] void input_fail(const std::filesystem::path& file, const std::string& what) {
  throw InputError(fmt::format("{}: {}", file.string(), what));
}

// Reads a string from an attribute or dataset element buffer of the given type.
std::string fixed_string(const std::vector<char>& buf, std::size_t offset, std::size_t size) {
  std::string s(buf.data() + offset, size);
  const auto end = s.find('\0');
  if (end != std::string::npos) s.resize(end);
  while (!s.empty() && s.back() == ' ') s.pop_back();  // space-padded fixed strings
  return s;
}

}  // namespace

H5InputFile::H5InputFile(std::filesystem::path path) : path_(std::move(path)) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path_, ec)) input_fail(path_, "no such file");
  if (H5Fis_hdf5(path_.c_str()) <= 0)
    input_fail(path_, "not an HDF5 file (expected a sabat output file)");
  id_ = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id_ < 0) input_fail(path_, "cannot open the HDF5 file (permissions, or it is damaged)");
}

H5InputFile::~H5InputFile() {
  if (id_ >= 0) H5Fclose(id_);
}

bool H5InputFile::exists(const std::string& object) const {
  if (object.empty() || object == "/") return true;
  // Check each link along the path: H5Lexists fails on a missing parent.
  std::size_t pos = object[0] == '/' ? 1 : 0;
  while (true) {
    const std::size_t next = object.find('/', pos);
    const std::string prefix = object.substr(0, next);
    if (H5Lexists(id_, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (next == std::string::npos) return true;
    pos = next + 1;
  }
}

bool H5InputFile::is_bare_dimension(const std::string& dataset) const {
  if (!exists(dataset)) return false;
  const hid_t ds = H5Dopen2(id_, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) return false;
  Closer cd{ds, H5Dclose};
  if (H5DSis_scale(ds) <= 0) return false;
  char name[64] = {};
  if (H5DSget_scale_name(ds, name, sizeof name) <= 0) return false;
  return std::string_view(name).starts_with(kNotAVariable);
}

bool H5InputFile::is_dimension_scale(const std::string& dataset) const {
  if (!exists(dataset)) return false;
  const hid_t ds = H5Dopen2(id_, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) return false;
  Closer cd{ds, H5Dclose};
  return H5DSis_scale(ds) > 0;
}

bool H5InputFile::has_attribute(const std::string& object, const std::string& name) const {
  if (!exists(object)) return false;
  return H5Aexists_by_name(id_, object.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

std::string H5InputFile::string_attribute(const std::string& object,
                                          const std::string& name) const {
  if (!has_attribute(object, name))
    input_fail(path_, fmt::format("no attribute '{}' on '{}'", name, object));
  const hid_t a = H5Aopen_by_name(id_, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) input_fail(path_, fmt::format("cannot open attribute '{}' of '{}'", name, object));
  Closer ca{a, H5Aclose};
  const hid_t type = H5Aget_type(a);
  Closer ct{type, H5Tclose};
  if (H5Tget_class(type) != H5T_STRING)
    input_fail(path_, fmt::format("attribute '{}' of '{}' is not a string", name, object));
  if (H5Tis_variable_str(type) > 0) {
    char* buf = nullptr;
    check(H5Aread(a, type, &buf), "read attribute " + name);
    std::string s = buf ? buf : "";
    H5free_memory(buf);
    return s;
  }
  const std::size_t size = H5Tget_size(type);
  std::vector<char> buf(size + 1, '\0');
  check(H5Aread(a, type, buf.data()), "read attribute " + name);
  return fixed_string(buf, 0, size);
}

double H5InputFile::numeric_attribute(const std::string& object, const std::string& name) const {
  if (!has_attribute(object, name))
    input_fail(path_, fmt::format("no attribute '{}' on '{}'", name, object));
  const hid_t a = H5Aopen_by_name(id_, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) input_fail(path_, fmt::format("cannot open attribute '{}' of '{}'", name, object));
  Closer ca{a, H5Aclose};
  const hid_t type = H5Aget_type(a);
  Closer ct{type, H5Tclose};
  const H5T_class_t cls = H5Tget_class(type);
  const hid_t space = H5Aget_space(a);
  Closer cs{space, H5Sclose};
  if ((cls != H5T_INTEGER && cls != H5T_FLOAT) || H5Sget_simple_extent_npoints(space) != 1)
    input_fail(path_, fmt::format("attribute '{}' of '{}' is not a number", name, object));
  double v = 0.0;
  check(H5Aread(a, H5T_NATIVE_DOUBLE, &v), "read attribute " + name);
  return v;
}

std::vector<std::size_t> H5InputFile::shape(const std::string& dataset) const {
  if (!exists(dataset)) input_fail(path_, fmt::format("no dataset '{}'", dataset));
  const hid_t ds = H5Dopen2(id_, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) input_fail(path_, fmt::format("'{}' is not a dataset", dataset));
  Closer cd{ds, H5Dclose};
  const hid_t space = H5Dget_space(ds);
  Closer cs{space, H5Sclose};
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return std::vector<std::size_t>(dims.begin(), dims.end());
}

std::vector<double> H5InputFile::doubles(const std::string& dataset) const {
  if (!exists(dataset)) input_fail(path_, fmt::format("no dataset '{}'", dataset));
  const hid_t ds = H5Dopen2(id_, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) input_fail(path_, fmt::format("'{}' is not a dataset", dataset));
  Closer cd{ds, H5Dclose};
  const hid_t type = H5Dget_type(ds);
  Closer ct{type, H5Tclose};
  const H5T_class_t cls = H5Tget_class(type);
  if (cls != H5T_INTEGER && cls != H5T_FLOAT)
    input_fail(path_, fmt::format("dataset '{}' is not numeric", dataset));
  const hid_t space = H5Dget_space(ds);
  Closer cs{space, H5Sclose};
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<double> out(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  if (n > 0)
    check(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
          "read " + dataset);
  return out;
}

std::vector<double> H5InputFile::doubles_2d(const std::string& dataset, std::size_t& rows,
                                            std::size_t& cols) const {
  const std::vector<std::size_t> dims = shape(dataset);
  if (dims.size() != 2)
    input_fail(path_, fmt::format("dataset '{}' has rank {}, expected 2", dataset, dims.size()));
  rows = dims[0];
  cols = dims[1];
  return doubles(dataset);
}

std::vector<std::string> H5InputFile::strings(const std::string& dataset) const {
  if (!exists(dataset)) input_fail(path_, fmt::format("no dataset '{}'", dataset));
  const hid_t ds = H5Dopen2(id_, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) input_fail(path_, fmt::format("'{}' is not a dataset", dataset));
  Closer cd{ds, H5Dclose};
  const hid_t type = H5Dget_type(ds);
  Closer ct{type, H5Tclose};
  if (H5Tget_class(type) != H5T_STRING)
    input_fail(path_, fmt::format("dataset '{}' does not hold strings", dataset));
  const hid_t space = H5Dget_space(ds);
  Closer cs{space, H5Sclose};
  const auto n =
      static_cast<std::size_t>(std::max<hssize_t>(H5Sget_simple_extent_npoints(space), 0));
  std::vector<std::string> out;
  out.reserve(n);
  if (n == 0) return out;
  if (H5Tis_variable_str(type) > 0) {
    std::vector<char*> ptrs(n, nullptr);
    check(H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "read " + dataset);
    for (char* p : ptrs) out.emplace_back(p ? p : "");
    H5Dvlen_reclaim(type, space, H5P_DEFAULT, ptrs.data());
    return out;
  }
  const std::size_t size = H5Tget_size(type);
  std::vector<char> buf(n * size + 1, '\0');
  check(H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "read " + dataset);
  for (std::size_t i = 0; i < n; ++i) out.push_back(fixed_string(buf, i * size, size));
  return out;
}

std::vector<std::string> H5InputFile::children(const std::string& group) const {
  if (!exists(group)) input_fail(path_, fmt::format("no group '{}'", group));
  const hid_t g = H5Gopen2(id_, group.c_str(), H5P_DEFAULT);
  if (g < 0) input_fail(path_, fmt::format("'{}' is not a group", group));
  Closer cg{g, H5Gclose};
  H5G_info_t info;
  check(H5Gget_info(g, &info), "H5Gget_info " + group);
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) continue;
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                       H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(len));
    names.push_back(name);
  }
  return names;
}

}  // namespace sabat::io
