// Kill and resume (sabat/ensemble/checkpoint.hpp) through the sabat binary:
// an ensemble and a window killed at several points (by the
// --test-kill-after hook, which raises SIGKILL once k members are
// checkpointed, and by a real kill -9 of a running process) and resumed give
// datasets bitwise identical to an uninterrupted run; a torn last record is
// dropped; a resume with another configuration is refused.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "sabat/core/error.hpp"
#include "sabat/ensemble/checkpoint.hpp"
#include "sabat/ensemble/run_buffer.hpp"
#include "sabat/io/hdf5.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSource = SABAT_SOURCE_DIR;

fs::path temp_dir(const std::string& tag) {
  static int counter = 0;
  const fs::path d =
      fs::temp_directory_path() /
      ("sabat-resume-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Result {
  int status = 0;
  std::string err;
  int code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
  int signal() const { return WIFSIGNALED(status) ? WTERMSIG(status) : 0; }
};

Result sabat(const std::string& args, const fs::path& cwd) {
  const fs::path err = cwd / ".stderr";
  const std::string cmd = "cd '" + cwd.string() + "' && exec " + std::string(SABAT_BINARY) + " " +
                          args + " > /dev/null 2> '" + err.string() + "'";
  Result r;
  r.status = std::system(cmd.c_str());
  r.err = slurp(err);
  fs::remove(err);
  return r;
}

// 24 members of 1 h flights over two December dates, three sampled
// parameters and tracks (every per-member array of the output).
std::string ensemble_text(int members) {
  return "name = \"resume\"\nmembers = " + std::to_string(members) +
         "\nseed = 11\nduration_s = 3600.0\n"
         "[flight]\nname = \"inline\"\n"
         "[flight.balloon]\nvolume_m3 = 340000.0\nfilm_mass_kg = 1400.0\n"
         "[flight.payload]\nmass_kg = 2000.0\n"
         "[flight.ballast]\nmass_kg = 400.0\nreserve_kg = 50.0\n"
         "[flight.gas]\nfree_lift = 0.16\n"
         "[soundings]\nfolder = \"" +
         kSource +
         "/soundings/ny-alesund\"\nyears = [2019]\nmonths = [12]\ndays = [1, 2]\nhours = [12]\n"
         "draw = \"random\"\n"
         "[statistics]\ngrid_step_s = 60.0\ndiscard_landed_before_s = 0.0\ntracks = true\n"
         "track_step_s = 300.0\n"
         "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.12\n"
         "max = 0.2\n"
         "[[uncertain]]\nname = \"drag.K_CD\"\ndistribution = \"normal\"\nmean = 19.8\n"
         "sigma = 1.2\n"
         "[[uncertain]]\nname = \"launch.time_offset_s\"\ndistribution = \"uniform\"\n"
         "min = -600\nmax = 600\n";
}

// Three January candidates, 6 members each, 3.5 h flights and 1 h descent.
std::string window_text() {
  const std::string e = kSource + "/ensembles/";
  return "name = \"resume window\"\nmembers = 6\nseed = 7\nflight = \"" + e +
         "isa-per-axis.toml\"\n"
         "[soundings]\nglob = \"" +
         kSource +
         "/soundings/ny-alesund/ID_01004_2019*\"\nhours = [12]\n"
         "[statistics]\ngrid_step_s = 120.0\n"
         "[candidates]\nfrom = \"2019-01-01T12:00:00Z\"\nto = \"2019-01-03T12:00:00Z\"\n"
         "[mission]\nmin_float_altitude_m = 30000.0\nmin_float_duration_s = 1800.0\n"
         "flight_time_s = 12600.0\ndescent_allowance_s = 3600.0\n"
         "recovery_area = \"" +
         e + "svalbard-recovery.geojson\"\nforbidden_zones = \"" + e +
         "longyearbyen-forbidden.geojson\"\nmax_landing_distance_km = 200.0\n"
         "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.15\n"
         "max = 0.25\n";
}

// Every dataset of an HDF5 file, by path, as bytes: numeric data in its
// native type, strings joined with NUL.
struct Datasets {
  std::vector<std::string> names;
};

herr_t collect(hid_t group, const char* name, const H5L_info_t*, void* data) {
  const hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
  if (obj < 0) return 0;
  if (H5Iget_type(obj) == H5I_DATASET) static_cast<Datasets*>(data)->names.emplace_back(name);
  H5Oclose(obj);
  return 0;
}

std::string dataset_bytes(const fs::path& file, const std::string& name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t ds = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  const hid_t type = H5Dget_type(ds);
  const hid_t space = H5Dget_space(ds);
  std::string out;
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  for (hsize_t d : dims) out += std::to_string(d) + "x";
  out += "|";
  const bool is_string = H5Tget_class(type) == H5T_STRING;
  H5Tclose(type);
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(f);
  if (is_string) {
    for (const std::string& s : sabat::io::H5InputFile(file).strings(name)) out += s + '\0';
    return out;
  }
  const hid_t f2 = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t ds2 = H5Dopen2(f2, name.c_str(), H5P_DEFAULT);
  const hid_t t2 = H5Dget_type(ds2);
  const hid_t native = H5Tget_native_type(t2, H5T_DIR_ASCEND);
  const hid_t s2 = H5Dget_space(ds2);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(s2));
  std::string buf(n * H5Tget_size(native), '\0');
  if (n) H5Dread(ds2, native, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  H5Sclose(s2);
  H5Tclose(native);
  H5Tclose(t2);
  H5Dclose(ds2);
  H5Fclose(f2);
  return out + buf;
}

// Asserts that two files hold the same datasets with the same bytes.
void expect_same_datasets(const fs::path& a, const fs::path& b) {
  Datasets da, db;
  for (auto [file, list] : {std::pair{&a, &da}, std::pair{&b, &db}}) {
    const hid_t f = H5Fopen(file->c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0) << *file;
    H5Lvisit(f, H5_INDEX_NAME, H5_ITER_INC, collect, list);
    H5Fclose(f);
  }
  ASSERT_EQ(da.names, db.names);
  ASSERT_GT(da.names.size(), 20u);
  for (const std::string& n : da.names)
    EXPECT_TRUE(dataset_bytes(a, n) == dataset_bytes(b, n)) << n << " differs";
}

TEST(Resume, TheComparisonSeesOneDifferingMember) {
  // The comparison of the tests below, checked on two runs that differ only
  // in the seed: the sampled values and the members' results differ.
  const fs::path d = temp_dir("compare");
  std::ofstream(d / "e.toml") << ensemble_text(4);
  ASSERT_EQ(sabat("ensemble e.toml --quiet -o a.h5", d).code(), 0);
  ASSERT_EQ(sabat("ensemble e.toml --quiet -o b.h5 --seed 12", d).code(), 0);
  EXPECT_EQ(dataset_bytes(d / "a.h5", "members/id"), dataset_bytes(d / "b.h5", "members/id"));
  EXPECT_NE(dataset_bytes(d / "a.h5", "members/sampled"),
            dataset_bytes(d / "b.h5", "members/sampled"));
  EXPECT_NE(dataset_bytes(d / "a.h5", "tracks/lat_deg"),
            dataset_bytes(d / "b.h5", "tracks/lat_deg"));
}

TEST(Resume, EnsembleKilledAtSeveralPointsResumesToTheSameDatasets) {
  const fs::path d = temp_dir("ensemble");
  std::ofstream(d / "e.toml") << ensemble_text(24);
  ASSERT_EQ(sabat("ensemble e.toml --quiet --threads 2 -o full.h5", d).code(), 0);
  ASSERT_FALSE(fs::exists(d / "full.h5.checkpoint"));  // removed after the final write
  // Killed after 1, 9 and 23 of 24 members; the first resume is killed again.
  for (int k : {1, 9, 23}) {
    const std::string part = "part" + std::to_string(k) + ".h5";
    Result r = sabat("ensemble e.toml --quiet --threads 2 -o " + part + " --test-kill-after " +
                         std::to_string(k),
                     d);
    ASSERT_EQ(r.signal(), SIGKILL) << r.err;
    EXPECT_FALSE(fs::exists(d / part));
    ASSERT_TRUE(fs::exists(d / (part + ".checkpoint")));
    if (k == 1) {
      r = sabat("ensemble e.toml --quiet --threads 1 --resume -o " + part + " --test-kill-after 5",
                d);
      ASSERT_EQ(r.signal(), SIGKILL) << r.err;
      EXPECT_NE(r.err.find("1 member(s) already done"), std::string::npos) << r.err;
    }
    r = sabat("ensemble e.toml --threads 1 --quiet --resume -o " + part, d);
    ASSERT_EQ(r.code(), 0) << r.err;
    EXPECT_NE(r.err.find(std::to_string(k == 1 ? 6 : k) + " member(s) already done"),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(d / (part + ".checkpoint")));
    expect_same_datasets(d / "full.h5", d / part);
  }
}

TEST(Resume, TornLastRecordIsDroppedAndTheRestUsed) {
  const fs::path d = temp_dir("torn");
  std::ofstream(d / "e.toml") << ensemble_text(12);
  ASSERT_EQ(sabat("ensemble e.toml --quiet --threads 2 -o full.h5", d).code(), 0);
  ASSERT_EQ(sabat("ensemble e.toml --quiet -o part.h5 --test-kill-after 5", d).signal(), SIGKILL);
  // A crash in the middle of a write: the last record loses its end.
  const fs::path ck = d / "part.h5.checkpoint";
  fs::resize_file(ck, fs::file_size(ck) - 7);
  const Result r = sabat("ensemble e.toml --quiet --resume -o part.h5", d);
  ASSERT_EQ(r.code(), 0) << r.err;
  EXPECT_NE(r.err.find("4 member(s) already done (a torn last record was dropped)"),
            std::string::npos)
      << r.err;
  expect_same_datasets(d / "full.h5", d / "part.h5");
}

TEST(Resume, AnotherConfigurationIsRefused) {
  const fs::path d = temp_dir("refuse");
  std::ofstream(d / "e.toml") << ensemble_text(12);
  ASSERT_EQ(sabat("ensemble e.toml --quiet -o part.h5 --test-kill-after 4", d).signal(), SIGKILL);
  const std::string ck = slurp(d / "part.h5.checkpoint");
  for (const char* args : {"--seed 12", "--members 13", "--reference"}) {
    const Result r = sabat(std::string("ensemble e.toml --quiet --resume -o part.h5 ") + args, d);
    EXPECT_EQ(r.code(), 2) << args;
    EXPECT_NE(r.err.find("refusing to mix them"), std::string::npos) << args << ": " << r.err;
  }
  std::string text = ensemble_text(12);
  text.replace(text.find("free_lift = 0.16"), 16, "free_lift = 0.17");
  std::ofstream(d / "e.toml") << text;
  Result r = sabat("ensemble e.toml --quiet --resume -o part.h5", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_EQ(slurp(d / "part.h5.checkpoint"), ck);  // a refused resume leaves it as it was
  EXPECT_FALSE(fs::exists(d / "part.h5"));
  // A changed sounding file changes the fingerprint too.
  fs::create_directories(d / "snd");
  for (const char* f : {"ID_01004_201912011200.txt", "ID_01004_201912021200.txt"})
    fs::copy_file(kSource + "/soundings/ny-alesund/" + f, d / "snd" / f);
  text = ensemble_text(12);
  text.replace(text.find(kSource + "/soundings/ny-alesund"),
               (kSource + "/soundings/ny-alesund").size(), (d / "snd").string());
  std::ofstream(d / "e.toml") << text;
  ASSERT_EQ(sabat("ensemble e.toml --quiet -o p2.h5 --test-kill-after 4", d).signal(), SIGKILL);
  std::ofstream(d / "snd" / "ID_01004_201912021200.txt", std::ios::app) << "\n";
  r = sabat("ensemble e.toml --quiet --resume -o p2.h5", d);
  EXPECT_EQ(r.code(), 2) << r.err;
  EXPECT_NE(r.err.find("refusing to mix them"), std::string::npos) << r.err;
}

TEST(Resume, FullDiskWhileCheckpointingStopsTheRunAndResumes) {
  const fs::path d = temp_dir("full");
  std::ofstream(d / "e.toml") << ensemble_text(24);
  ASSERT_EQ(sabat("ensemble e.toml --quiet --threads 2 -o full.h5", d).code(), 0);
  // A disk that fills up: a file-size limit of 12 blocks of 512 bytes
  // (a few records), with SIGXFSZ ignored so that write() fails with EFBIG
  // as it would with ENOSPC.
  const std::string cmd = "cd '" + d.string() + "' && trap '' XFSZ && ulimit -f 12 && exec " +
                          std::string(SABAT_BINARY) +
                          " ensemble e.toml --quiet --threads 2 -o part.h5 2> err.txt";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = slurp(d / "err.txt");
  EXPECT_NE(err.find("writing the checkpoint"), std::string::npos) << err;
  EXPECT_NE(err.find("--resume"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d / "part.h5"));
  const Result r = sabat("ensemble e.toml --quiet --threads 2 --resume -o part.h5", d);
  ASSERT_EQ(r.code(), 0) << r.err;
  EXPECT_NE(r.err.find("already done"), std::string::npos) << r.err;
  expect_same_datasets(d / "full.h5", d / "part.h5");
}

TEST(Resume, CheckpointIsNeverWrittenThroughASymlink) {
  const fs::path d = temp_dir("cklink");
  std::ofstream(d / "e.toml") << ensemble_text(4);
  std::ofstream(d / "precious.txt") << "keep me";
  fs::create_symlink("precious.txt", d / "out.h5.checkpoint");
  for (const char* args : {"", " --resume"}) {
    const Result r = sabat(std::string("ensemble e.toml --quiet -o out.h5") + args, d);
    EXPECT_EQ(r.code(), 2) << args;
    EXPECT_NE(r.err.find("not a checkpoint"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(d / "precious.txt"), "keep me");
  EXPECT_TRUE(fs::is_symlink(d / "out.h5.checkpoint"));
  EXPECT_FALSE(fs::exists(d / "out.h5"));
}

TEST(Resume, RealKillNineOfARunningEnsemble) {
  const fs::path d = temp_dir("kill9");
  std::ofstream(d / "e.toml") << ensemble_text(120);
  ASSERT_EQ(sabat("ensemble e.toml --quiet --threads 2 -o full.h5", d).code(), 0);
  const fs::path ck = d / "part.h5.checkpoint";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::chdir(d.c_str());
    ::execl(SABAT_BINARY, SABAT_BINARY, "ensemble", "e.toml", "--quiet", "--threads", "2", "-o",
            "part.h5", nullptr);
    ::_exit(127);
  }
  // Wait until some members are recorded (the header is under 200 bytes, a
  // record about 1 kB), then kill it as a power cut would.
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  while (fs::file_size(ck, ec) < 10000 || ec) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(60)) break;
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
  EXPECT_FALSE(fs::exists(d / "part.h5"));
  const Result r = sabat("ensemble e.toml --quiet --threads 2 --resume -o part.h5", d);
  ASSERT_EQ(r.code(), 0) << r.err;
  EXPECT_NE(r.err.find("already done"), std::string::npos) << r.err;
  expect_same_datasets(d / "full.h5", d / "part.h5");
}

TEST(Resume, WindowKilledAndResumedGivesTheSameDatasets) {
  const fs::path d = temp_dir("window");
  std::ofstream(d / "w.toml") << window_text();
  ASSERT_EQ(sabat("window w.toml --quiet --threads 2 -o full.h5 --csv full.csv", d).code(), 0);
  // 18 flights: killed in the first candidate and in the last one.
  for (int k : {4, 15}) {
    const std::string part = "part" + std::to_string(k);
    Result r = sabat("window w.toml --quiet --threads 2 -o " + part + ".h5 --test-kill-after " +
                         std::to_string(k),
                     d);
    ASSERT_EQ(r.signal(), SIGKILL) << r.err;
    r = sabat(
        "window w.toml --quiet --threads 1 --resume -o " + part + ".h5 --csv " + part + ".csv", d);
    ASSERT_EQ(r.code(), 0) << r.err;
    EXPECT_NE(r.err.find(std::to_string(k) + " member(s) already done"), std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(d / (part + ".h5.checkpoint")));
    expect_same_datasets(d / "full.h5", d / (part + ".h5"));
    EXPECT_EQ(slurp(d / "full.csv"), slurp(d / (part + ".csv")));
  }
  // Another seed is another run.
  ASSERT_EQ(sabat("window w.toml --quiet -o p.h5 --test-kill-after 3", d).signal(), SIGKILL);
  std::string text = window_text();
  text.replace(text.find("seed = 7"), 8, "seed = 8");
  std::ofstream(d / "w.toml") << text;
  const Result r = sabat("window w.toml --quiet --resume -o p.h5", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("refusing to mix them"), std::string::npos) << r.err;
}

}  // namespace

namespace {
sabat::ensemble::EnsembleRun one_member(std::int64_t id) {
  sabat::ensemble::EnsembleRun r;
  sabat::ensemble::MemberRecord m;
  m.id = id;
  m.summary.message = "member " + std::to_string(id);
  r.members.push_back(m);
  return r;
}
}  // namespace

// A live checkpoint is locked (flock): a second run on the same output is
// refused with the file named, before it truncates or reads anything; once
// the first run ends, the file can be taken over.
TEST(Resume, LiveCheckpointIsLockedAgainstASecondRun) {
  namespace se = sabat::ensemble;
  const fs::path d = temp_dir("lock");
  const fs::path ck = d / "out.h5.checkpoint";
  const se::RunFingerprint fp{42, "test run"};
  {
    se::Checkpoint a(ck, fp, false);
    a.record(0, one_member(0));
    a.flush();
    const auto size = fs::file_size(ck);
    for (bool resume : {false, true}) {
      try {
        se::Checkpoint b(ck, fp, resume);
        ADD_FAILURE() << "a second checkpoint on a live one was opened";
      } catch (const sabat::InputError& e) {
        EXPECT_NE(std::string(e.what()).find(ck.string() + ": the checkpoint is in use by another "
                                                           "running sabat"),
                  std::string::npos)
            << e.what();
      }
      EXPECT_EQ(fs::file_size(ck), size) << resume;  // not truncated
    }
  }
  se::Checkpoint c(ck, fp, true);
  EXPECT_EQ(c.restored_count(), 1u);
}

// The resume note says what was dropped: a torn last record, or a corrupt
// record inside the file (with the members after it flown again).
TEST(Resume, RepairNotesTellTornTailFromCorruptionInside) {
  namespace se = sabat::ensemble;
  const fs::path d = temp_dir("notes");
  const fs::path ck = d / "out.h5.checkpoint";
  const se::RunFingerprint fp{7, "test run"};
  {
    se::Checkpoint a(ck, fp, false);
    for (int k = 0; k < 3; ++k) a.record(0, one_member(k));
  }
  std::string bytes = slurp(ck);
  const auto header = se::checkpoint_header(fp).size();
  const auto rec = (bytes.size() - header) / 3;
  // Torn: the last record loses 7 bytes.
  {
    std::ofstream(ck, std::ios::binary) << bytes.substr(0, bytes.size() - 7);
    const se::Checkpoint c(ck, fp, true);
    EXPECT_EQ(c.restored_count(), 2u);
    EXPECT_EQ(c.repair_note(), "a torn last record was dropped");
  }
  // Corrupt inside: a byte of the second record's payload flipped. The
  // note names the record, what is wrong, the bytes dropped from it to the
  // end and the intact record behind it.
  {
    std::string bad = bytes;
    bad[header + rec + 20] = static_cast<char>(bad[header + rec + 20] ^ 0x5a);
    std::ofstream(ck, std::ios::binary) << bad;
    const se::Checkpoint c(ck, fp, true);
    EXPECT_EQ(c.restored_count(), 1u);
    EXPECT_EQ(c.repair_note(),
              fmt::format("the record at byte {} is corrupt (its checksum does not hold): it and "
                          "everything after it ({} bytes) were dropped, among them 1 intact "
                          "record(s) behind the damage; their members are flown again",
                          header + rec, 2 * rec));
  }
  // Corrupt inside, in the second record's length: it then claims more
  // bytes than the file holds, as a torn last write would, but an intact
  // record lies behind it: corruption, not a torn write.
  {
    std::string bad = bytes;
    const std::uint64_t len = 1000000;
    std::memcpy(bad.data() + header + rec + 8, &len, 8);
    std::ofstream(ck, std::ios::binary) << bad;
    const se::Checkpoint c(ck, fp, true);
    EXPECT_EQ(c.restored_count(), 1u);
    EXPECT_EQ(c.repair_note(),
              fmt::format("the record at byte {} is corrupt (it declares 1000000 payload bytes, "
                          "more than the {} after its head): it and everything after it ({} "
                          "bytes) were dropped, among them 1 intact record(s) behind the damage; "
                          "their members are flown again",
                          header + rec, 2 * rec - 16, 2 * rec));
  }
  // Duplicated records: the last record appended once more (bytes for
  // bytes) and member 1 recorded again with another content. Each member
  // counts once and its first record is used; the note says how many were
  // ignored and how many differ.
  {
    std::string dup = bytes + bytes.substr(header + 2 * rec, rec);
    sabat::ensemble::EnsembleRun other = one_member(1);
    other.members[0].summary.message = "member 1 again";
    const std::vector<std::byte> r1 = se::checkpoint_record(0, se::pack_members(other));
    dup.append(reinterpret_cast<const char*>(r1.data()), r1.size());
    std::ofstream(ck, std::ios::binary) << dup;
    const se::Checkpoint c(ck, fp, true);
    EXPECT_EQ(c.restored_count(), 3u);
    EXPECT_TRUE(c.repaired());
    EXPECT_EQ(c.repair_note(),
              "2 duplicated record(s) of members already read were ignored (the first record of "
              "each member is used; 1 of them differ from it)");
    const se::EnsembleRun back = c.restored(0, 0, 0);
    ASSERT_EQ(back.members.size(), 3u);
    for (std::int64_t k = 0; k < 3; ++k) {
      EXPECT_EQ(back.members[static_cast<std::size_t>(k)].id, k);
      EXPECT_EQ(back.members[static_cast<std::size_t>(k)].summary.message,
                "member " + std::to_string(k));
    }
  }
  // The scan itself: the whole file, every record.
  const se::CheckpointScan s = se::scan_checkpoint(
      std::vector<std::byte>(reinterpret_cast<const std::byte*>(bytes.data()),
                             reinterpret_cast<const std::byte*>(bytes.data()) + bytes.size()));
  EXPECT_TRUE(s.header);
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(s.dropped_bytes, 0u);
}
