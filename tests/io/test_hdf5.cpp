// The HDF5 layer (io/hdf5.hpp) on its own: dimension scales, CF attributes,
// no object timestamps, the atomic commit, errors as exceptions with every
// identifier closed.

#include <gtest/gtest.h>

#include <hdf5.h>
#include <hdf5_hl.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "sabat/core/error.hpp"
#include "sabat/io/hdf5.hpp"

namespace fs = std::filesystem;
using sabat::RunError;
using sabat::io::H5Group;
using sabat::io::H5InputFile;
using sabat::io::H5OutputFile;

namespace {

fs::path temp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sabat-hdf5-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A small file of every kind of object the writers use.
void write_sample(const fs::path& path) {
  H5OutputFile f(path);
  f.attribute("file_type", std::string("test"));
  H5Group g = f.group("members");
  g.write("x", std::vector<double>{1.0, 2.0, 3.0}, "m", "a length", {"member"});
  g.write("k", std::vector<std::int64_t>{4, 5, 6}, "1", "a count", {"member"});
  g.write("s", std::vector<std::string>{"a", "bb", "ccc"}, "a label", {"member"});
  g.write_2d("m", {1, 2, 3, 4, 5, 6}, 3, 2, "s", "a table", {"member", "column"});
  g.write_scalar("c", 7.0, "kg", "a scalar");
  H5Group t = f.group("trajectory");
  t.write_coordinate("time", {0.0, 30.0}, "s", "time since launch");
  t.write("altitude", std::vector<double>{10.0, 200.0}, "m", "altitude", {"time"});
  f.commit();
}

std::string scale_name(hid_t ds) {
  char buf[128] = {};
  H5DSget_scale_name(ds, buf, sizeof buf);
  return buf;
}

}  // namespace

TEST(Hdf5, DimensionScalesAndCfAttributes) {
  const fs::path p = temp("dims.h5");
  write_sample(p);
  const hid_t file = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  // Each named dimension is a scale of its group, attached to the right axis.
  const hid_t x = H5Dopen2(file, "members/x", H5P_DEFAULT);
  const hid_t m = H5Dopen2(file, "members/m", H5P_DEFAULT);
  const hid_t member = H5Dopen2(file, "members/member", H5P_DEFAULT);
  const hid_t column = H5Dopen2(file, "members/column", H5P_DEFAULT);
  EXPECT_GT(H5DSis_scale(member), 0);
  EXPECT_GT(H5DSis_attached(x, member, 0), 0);
  EXPECT_GT(H5DSis_attached(m, member, 0), 0);
  EXPECT_GT(H5DSis_attached(m, column, 1), 0);
  EXPECT_EQ(H5DSis_attached(m, column, 0), 0);
  // A dimension without values carries the netCDF-4 marker and its length.
  EXPECT_EQ(scale_name(member), "This is a netCDF dimension but not a netCDF variable.         3");
  // A coordinate variable is its own scale, named after itself.
  const hid_t time = H5Dopen2(file, "trajectory/time", H5P_DEFAULT);
  const hid_t alt = H5Dopen2(file, "trajectory/altitude", H5P_DEFAULT);
  EXPECT_EQ(scale_name(time), "time");
  EXPECT_GT(H5DSis_attached(alt, time, 0), 0);
  // No creation or modification times on any object (HDF5 stores 0 when off).
  for (hid_t obj : {file, x, time}) {
    H5O_info_t info;
    ASSERT_GE(H5Oget_info2(obj, &info, H5O_INFO_TIME), 0);
    EXPECT_EQ(info.ctime, 0);
    EXPECT_EQ(info.mtime, 0);
  }
  for (hid_t id : {x, m, member, column, time, alt}) H5Dclose(id);
  H5Fclose(file);

  const H5InputFile in(p);
  EXPECT_EQ(in.string_attribute("members/x", "units"), "m");
  EXPECT_EQ(in.string_attribute("members/x", "long_name"), "a length");
  EXPECT_EQ(in.string_attribute("members/s", "units"), "1");
  EXPECT_EQ(in.string_attribute("members/c", "units"), "kg");
  EXPECT_TRUE(in.is_bare_dimension("members/member"));
  EXPECT_FALSE(in.is_bare_dimension("trajectory/time"));  // has values
  EXPECT_FALSE(in.is_bare_dimension("members/x"));
  EXPECT_EQ(in.doubles("members/m"), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(in.strings("members/s"), (std::vector<std::string>{"a", "bb", "ccc"}));
  fs::remove(p);
}

// Tables of rank 2 and 3 along named dimensions (the window file's
// [candidate][member][...] datasets), integer coordinates, string tables
// and attributes on written objects.
TEST(Hdf5, RankThreeTablesAndIntegerCoordinates) {
  const fs::path p = temp("nd.h5");
  {
    H5OutputFile f(p);
    H5Group g = f.group("members");
    g.write_int_coordinate("candidate", std::vector<std::int64_t>{0, 1}, "1", "candidate index");
    std::vector<double> v(2 * 3 * 4);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<double>(i);
    g.write_nd("fails", v, {2, 3, 4}, "1", "a cube", {"candidate", "member", "risk"}, true);
    g.write_nd("status", std::vector<std::string>{"a", "b", "c", "d", "e", "f"}, {2, 3}, "labels",
               {"candidate", "member"});
    g.write_nd("k", std::vector<std::int64_t>{1, 2, 3, 4, 5, 6}, {2, 3}, "1", "counts",
               {"candidate", "member"});
    g.attribute_of("fails", "standard_name", "none");
    // A shape that does not hold the values, or a dimension of another length: errors.
    EXPECT_THROW(g.write_nd("bad", v, {2, 3}, "1", "x", {"candidate", "member"}), RunError);
    EXPECT_THROW(
        g.write_nd("bad2", std::vector<double>(9), {3, 3}, "1", "x", {"candidate", "member"}),
        RunError);
    f.commit();
  }
  const H5InputFile in(p);
  EXPECT_EQ(in.shape("members/fails"), (std::vector<std::size_t>{2, 3, 4}));
  EXPECT_EQ(in.doubles("members/fails")[23], 23.0);
  EXPECT_EQ(in.doubles("members/candidate"), (std::vector<double>{0, 1}));
  EXPECT_TRUE(in.is_dimension_scale("members/candidate"));
  EXPECT_FALSE(in.is_bare_dimension("members/candidate"));  // it has values
  EXPECT_TRUE(in.is_bare_dimension("members/member"));
  EXPECT_FALSE(in.is_dimension_scale("members/fails"));
  EXPECT_EQ(in.strings("members/status")[4], "e");
  EXPECT_EQ(in.shape("members/status"), (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(in.string_attribute("members/fails", "standard_name"), "none");
  EXPECT_EQ(in.string_attribute("members/fails", "units"), "1");
  fs::remove(p);
}

TEST(Hdf5, SameContentSameBytes) {
  const fs::path a = temp("a.h5"), b = temp("b.h5");
  write_sample(a);
  write_sample(b);
  const std::string ba = slurp(a), bb = slurp(b);
  ASSERT_GT(ba.size(), 1000u);
  EXPECT_TRUE(ba == bb);
  fs::remove(a);
  fs::remove(b);
}

TEST(Hdf5, ErrorsThrowAndLeaveNoFile) {
  const fs::path p = temp("bad.h5");
  fs::remove(p);
  {
    H5OutputFile f(p);
    H5Group g = f.group("g");
    g.write("x", std::vector<double>{1.0, 2.0}, "m", "x", {"n"});
    // A dimension keeps its length: a dataset of another length along it is refused.
    EXPECT_THROW(g.write("y", std::vector<double>{1.0, 2.0, 3.0}, "m", "y", {"n"}),
                 sabat::RunError);
    // One name per axis.
    EXPECT_THROW(g.write_2d("z", {1, 2}, 1, 2, "m", "z", {"n"}), sabat::RunError);
    // A name already used by a dataset is not a dimension.
    EXPECT_THROW(g.write("w", std::vector<double>{1.0}, "m", "w", {"x"}), sabat::RunError);
    // Never committed: nothing is written anywhere.
  }
  EXPECT_FALSE(fs::exists(p));
  for (const auto& e : fs::directory_iterator(p.parent_path()))
    EXPECT_EQ(e.path().filename().string().find("bad.h5"), std::string::npos) << e.path();
  // After the failures every identifier was closed: HDF5 has no object open.
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
}

TEST(Hdf5, CommitReplacesTheOldFileOnlyWhenComplete) {
  const fs::path p = temp("old.h5");
  { std::ofstream(p) << "old"; }
  {
    H5OutputFile f(p);
    f.attribute("a", 1.0);
    EXPECT_EQ(slurp(p), "old");  // nothing touches the target before commit()
    f.commit();
  }
  EXPECT_EQ(H5InputFile(p).numeric_attribute("/", "a"), 1.0);
  fs::remove(p);
}
