// Output safety of every command (sabat/io/output_file.hpp,
// pending_files.hpp, run_checks.hpp), through the sabat binary: outputs onto
// devices, FIFOs and symlinks, outputs that are inputs, interrupted writes,
// unwritable folders, memory estimates, export value checks.
//
// Devices are made with mknod in a temporary folder (never the real
// /dev/null); the tests that need mknod skip when the system refuses it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sabat/core/error.hpp"
#include "sabat/core/time.hpp"
#include "sabat/ensemble/config.hpp"
#include "sabat/ensemble/runner.hpp"
#include "sabat/flight/config.hpp"
#include "sabat/io/output_file.hpp"
#include "sabat/io/pending_files.hpp"
#include "sabat/outputs/run_checks.hpp"
#include "sabat/window/config.hpp"

namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& tag) {
  static int counter = 0;
  const fs::path d =
      fs::temp_directory_path() /
      ("sabat-out-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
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

void spit(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

struct Result {
  int status = 0;  // raw wait status
  std::string err;
  int code() const { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }
  int signal() const { return WIFSIGNALED(status) ? WTERMSIG(status) : 0; }
};

// Runs `sabat ARGS` (exec'd by the shell, so that its wait status is
// sabat's own) in `cwd`, stderr captured.
Result sabat(const std::string& args, const fs::path& cwd, const std::string& env = "") {
  static int counter = 0;
  const fs::path err =
      fs::temp_directory_path() /
      ("sabat-out-stderr-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  const std::string cmd = "cd '" + cwd.string() + "' && " + env + " exec " +
                          std::string(SABAT_BINARY) + " " + args + " > /dev/null 2> '" +
                          err.string() + "'";
  Result r;
  r.status = std::system(cmd.c_str());
  r.err = slurp(err);
  fs::remove(err);
  return r;
}

// A 10-minute flight in US76 (about 0.1 s to fly).
const char* kFlight = R"(name = "output test"
[launch]
time = "2020-06-21T12:00:00Z"
latitude_deg = 78.925
longitude_deg = 11.922
elevation_m = 15.5
[atmosphere]
model = "us76"
[balloon]
volume_m3 = 340000.0
film_mass_kg = 1400.0
[payload]
mass_kg = 2000.0
[ballast]
mass_kg = 400.0
reserve_kg = 50.0
[gas]
free_lift = 0.12
[termination]
max_flight_time_s = 600.0
[integrator]
output_interval_s = 10.0
)";

std::string ensemble_text(const std::string& folder, int members, double duration_s) {
  return "name = \"test\"\nmembers = " + std::to_string(members) +
         "\nseed = 7\nduration_s = " + std::to_string(duration_s) +
         "\n[flight]\nname = \"inline\"\n"
         "[flight.balloon]\nvolume_m3 = 340000.0\nfilm_mass_kg = 1400.0\n"
         "[flight.payload]\nmass_kg = 2000.0\n"
         "[flight.ballast]\nmass_kg = 400.0\nreserve_kg = 50.0\n"
         "[flight.gas]\nfree_lift = 0.16\n"
         "[soundings]\nfolder = \"" +
         folder +
         "\"\nyears = [2019]\nmonths = [12]\ndays = [1, 2]\nhours = [12]\n"
         "[statistics]\ngrid_step_s = 60.0\ndiscard_landed_before_s = 0.0\n"
         "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.12\n"
         "max = 0.2\n";
}

const std::string kSoundings = std::string(SABAT_SOURCE_DIR) + "/soundings/ny-alesund";

bool is_hdf5(const std::string& bytes) {
  return bytes.rfind("\x89HDF\r\n\x1a\n", 0) == 0;
}

std::vector<fs::path> partial_files(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".partial-") != std::string::npos)
      out.push_back(e.path());
  return out;
}

// ------------------------------------------------------------------ targets

TEST(OutputTarget, SymlinkChainIsFollowedAndKept) {
  const fs::path d = temp_dir("link");
  spit(d / "f.toml", kFlight);
  fs::create_directories(d / "sub");
  spit(d / "sub" / "old.h5", "old contents");
  fs::create_symlink("sub/old.h5", d / "a.h5");  // relative to the link's folder
  fs::create_symlink(d / "a.h5", d / "b.h5");    // absolute, to a link
  const sabat::io::OutputTarget t = sabat::io::resolve_output(d / "b.h5", "-o");
  EXPECT_EQ(t.kind, sabat::io::OutputTarget::Kind::Regular);
  EXPECT_EQ(fs::canonical(t.path), fs::canonical(d / "sub" / "old.h5"));

  const Result r = sabat("fly f.toml -q -o b.h5", d);
  ASSERT_EQ(r.code(), 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(d / "a.h5"));
  EXPECT_TRUE(fs::is_symlink(d / "b.h5"));
  EXPECT_EQ(fs::read_symlink(d / "a.h5"), fs::path("sub/old.h5"));
  EXPECT_TRUE(is_hdf5(slurp(d / "sub" / "old.h5")));  // the target was replaced
  EXPECT_TRUE(partial_files(d / "sub").empty());

  // A dangling link: its target is created, the link stays.
  fs::create_symlink("sub/new.csv", d / "n.csv");
  ASSERT_EQ(sabat("fly f.toml -q --csv n.csv", d).code(), 0);
  EXPECT_TRUE(fs::is_symlink(d / "n.csv"));
  EXPECT_EQ(slurp(d / "sub" / "new.csv").rfind("time_s,", 0), 0u);
}

TEST(OutputTarget, LoopsFoldersAndBlockDevicesAreRefused) {
  const fs::path d = temp_dir("refuse");
  spit(d / "f.toml", kFlight);
  fs::create_symlink("loop2", d / "loop1");
  fs::create_symlink("loop1", d / "loop2");
  Result r = sabat("fly f.toml -q -o loop1", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("-o loop1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("loop"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_symlink(d / "loop1"));

  fs::create_directories(d / "dir");
  fs::create_symlink("dir", d / "dirlink");
  r = sabat("fly f.toml -q --summary-json dirlink", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("folder"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_symlink(d / "dirlink"));

  if (::mknod((d / "disk").c_str(), S_IFBLK | 0600, makedev(7, 200)) == 0) {
    r = sabat("fly f.toml -q -o disk", d);
    EXPECT_EQ(r.code(), 2);
    EXPECT_NE(r.err.find("block device"), std::string::npos) << r.err;
    struct stat st {};
    ASSERT_EQ(::lstat((d / "disk").c_str(), &st), 0);
    EXPECT_TRUE(S_ISBLK(st.st_mode));
  }
}

TEST(OutputTarget, CharacterDeviceIsWrittenThroughNotReplaced) {
  const fs::path d = temp_dir("dev");
  spit(d / "f.toml", kFlight);
  // The null device's numbers (1, 3), under another name in a temporary folder.
  if (::mknod((d / "null").c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0)
    GTEST_SKIP() << "mknod is not permitted here";
  const Result r = sabat("fly f.toml -q -o null --csv null --summary-json null", d);
  ASSERT_EQ(r.code(), 0) << r.err;
  struct stat st {};
  ASSERT_EQ(::lstat((d / "null").c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_EQ(major(st.st_rdev), 1u);
  EXPECT_EQ(minor(st.st_rdev), 3u);
  EXPECT_TRUE(partial_files(d).empty());
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
    EXPECT_EQ(e.path().filename().string().find("sabat-null.partial-"), std::string::npos);
}

TEST(OutputTarget, FifoIsWrittenThroughNotReplaced) {
  const fs::path d = temp_dir("fifo");
  spit(d / "f.toml", kFlight);
  ASSERT_EQ(::mkfifo((d / "pipe").c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] {
    const int fd = ::open((d / "pipe").c_str(), O_RDONLY);
    char buf[65536];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) received.append(buf, n);
    ::close(fd);
  });
  const Result r = sabat("fly f.toml -q -o pipe", d);
  reader.join();
  ASSERT_EQ(r.code(), 0) << r.err;
  struct stat st {};
  ASSERT_EQ(::lstat((d / "pipe").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_TRUE(is_hdf5(received));  // the whole file came through the pipe
  EXPECT_GT(received.size(), 10000u);
}

// ------------------------------------------------------- outputs that are inputs

TEST(OutputIsInput, FlightFileAndSoundingAreRefusedByInode) {
  const fs::path d = temp_dir("input");
  const fs::path snd = d / "snd.txt";
  fs::copy_file(kSoundings + "/ID_01004_201912011200.txt", snd);
  std::string flight = kFlight;
  flight.replace(flight.find("time = \"2020-06-21T12:00:00Z\""), 29,
                 "time = \"2019-12-01T12:00:00Z\"");
  flight.replace(flight.find("model = \"us76\""), 14, "model = \"sounding\"\nfile = \"snd.txt\"");
  spit(d / "f.toml", flight);
  const std::string flight_before = slurp(d / "f.toml"), snd_before = slurp(snd);
  ASSERT_EQ(sabat("fly f.toml -q", d).code(), 0);  // the file is a valid flight

  fs::create_directories(d / "sub");
  fs::create_hard_link(d / "f.toml", d / "hard.toml");
  for (const std::string& args :
       std::vector<std::string>{"-o f.toml", "--csv ./f.toml", "--summary-json sub/../f.toml",
                                "-o hard.toml", "-o snd.txt", "--csv " + snd.string()}) {
    const Result r = sabat("fly f.toml -q " + args, d);
    EXPECT_EQ(r.code(), 2) << args;
    EXPECT_NE(r.err.find("an input of this run"), std::string::npos) << args << ": " << r.err;
  }
  EXPECT_EQ(slurp(d / "f.toml"), flight_before);
  EXPECT_EQ(slurp(snd), snd_before);
  EXPECT_TRUE(partial_files(d).empty());
}

// The input check is repeated when the output is written, and atomically
// with its rename: a path replaced during the run by a symlink or a hard
// link to an input is refused (RunError), the input left byte for byte.
TEST(OutputIsInput, InputSwappedInDuringTheRunIsNeverOverwritten) {
  namespace io = sabat::io;
  const fs::path d = temp_dir("swap");
  spit(d / "input.txt", "precious");
  io::RunInputs in;
  in.add_file(d / "input.txt", "the sounding file");
  io::check_outputs({{d / "out.txt", "-o"}}, in);  // passes: out.txt is new
  // Replaced by a symlink to the input after the check (during the flights).
  fs::create_symlink("input.txt", d / "out.txt");
  try {
    io::write_output_text(d / "out.txt", "result");
    ADD_FAILURE() << "the write went through";
  } catch (const sabat::RunError& e) {
    EXPECT_NE(std::string(e.what()).find("is now the sounding file"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(slurp(d / "input.txt"), "precious");
  fs::remove(d / "out.txt");
  // Replaced by a hard link to the input between the start of the write
  // and the rename: the exchange sees the input come out and swaps back.
  {
    io::AtomicOutput out(d / "out.txt");
    spit(out.temp_path(), "result");
    fs::create_hard_link(d / "input.txt", d / "out.txt");
    EXPECT_THROW(out.commit(), sabat::RunError);
  }
  EXPECT_EQ(slurp(d / "input.txt"), "precious");
  EXPECT_EQ(slurp(d / "out.txt"), "precious");  // the link, as it was
  EXPECT_TRUE(partial_files(d).empty());
  // An ordinary output is still replaced, and a new one created.
  fs::remove(d / "out.txt");
  spit(d / "out.txt", "old");
  io::write_output_text(d / "out.txt", "new");
  EXPECT_EQ(slurp(d / "out.txt"), "new");
  io::write_output_text(d / "new.txt", "fresh");
  EXPECT_EQ(slurp(d / "new.txt"), "fresh");
  EXPECT_TRUE(partial_files(d).empty());
  io::set_run_inputs({});
}

// The output folder removed during the run: a run error (exit 1) saying
// so, not an input error after the flights.
TEST(OutputIsInput, OutputFolderRemovedDuringTheRunIsARunError) {
  namespace io = sabat::io;
  const fs::path d = temp_dir("gone");
  fs::create_directories(d / "sub");
  io::check_outputs({{d / "sub/out.txt", "-o"}});
  fs::remove_all(d / "sub");
  try {
    io::write_output_text(d / "sub/out.txt", "result");
    ADD_FAILURE() << "no error";
  } catch (const sabat::RunError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist (it was checked before the run: it "
                                         "changed during the run"),
              std::string::npos)
        << e.what();
  }
}

TEST(OutputIsInput, EnsembleFileAndSoundingFolderAreRefused) {
  const fs::path d = temp_dir("ens-input");
  fs::create_directories(d / "snd");
  for (const char* f : {"ID_01004_201912011200.txt", "ID_01004_201912021200.txt"})
    fs::copy_file(kSoundings + "/" + f, d / "snd" / f);
  spit(d / "snd" / "notes.txt", "not a sounding\n");
  spit(d / "e.toml", ensemble_text((d / "snd").string(), 2, 600.0));
  const std::string before = slurp(d / "e.toml");
  const std::string snd_before = slurp(d / "snd" / "ID_01004_201912021200.txt");
  for (const char* args : {"-o e.toml", "-o snd/ID_01004_201912021200.txt",
                           "--summary-json ./snd/notes.txt", "-o snd/../e.toml"}) {
    const Result r = sabat(std::string("ensemble e.toml --quiet ") + args, d);
    EXPECT_EQ(r.code(), 2) << args;
    EXPECT_NE(r.err.find("an input of this run"), std::string::npos) << args << ": " << r.err;
  }
  EXPECT_EQ(slurp(d / "e.toml"), before);
  EXPECT_EQ(slurp(d / "snd" / "ID_01004_201912021200.txt"), snd_before);
  // Two outputs that are one file, spelled differently, before it exists.
  const Result r = sabat("ensemble e.toml --quiet -o out.h5 --summary-json ./out.h5", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("same file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "out.h5"));
}

TEST(OutputIsInput, ExportOntoItsOwnInputIsRefused) {
  const fs::path d = temp_dir("export-input");
  spit(d / "f.toml", kFlight);
  ASSERT_EQ(sabat("fly f.toml -q -o x.h5", d).code(), 0);
  const std::string before = slurp(d / "x.h5");
  for (const char* args : {"--csv x.h5", "--kml ./x.h5", "--geojson x.h5"}) {
    const Result r = sabat(std::string("export x.h5 ") + args, d);
    EXPECT_EQ(r.code(), 2) << args;
    EXPECT_NE(r.err.find("the file being exported"), std::string::npos) << r.err;
  }
  EXPECT_EQ(slurp(d / "x.h5"), before);
}

TEST(OutputIsInput, WindowAreaFilesAndWindowFileAreRefused) {
  const fs::path d = temp_dir("window-input");
  const std::string e = std::string(SABAT_SOURCE_DIR) + "/ensembles/";
  for (const char* f : {"svalbard-recovery.geojson", "longyearbyen-forbidden.geojson"})
    fs::copy_file(e + f, d / f);
  const std::string text =
      "name = \"w\"\nmembers = 2\nseed = 7\nflight = \"" + e +
      "isa-per-axis.toml\"\n[soundings]\nglob = \"" + kSoundings +
      "/ID_01004_2019010*\"\nhours = [12]\n[candidates]\nfrom = \"2019-01-01T12:00:00Z\"\n"
      "to = \"2019-01-02T12:00:00Z\"\n[mission]\nflight_time_s = 3600.0\n"
      "recovery_area = \"svalbard-recovery.geojson\"\n"
      "forbidden_zones = \"longyearbyen-forbidden.geojson\"\n";
  spit(d / "w.toml", text);
  const std::string area = slurp(d / "svalbard-recovery.geojson");
  for (const char* args :
       {"-o svalbard-recovery.geojson", "--csv ./longyearbyen-forbidden.geojson", "--csv w.toml"}) {
    const Result r = sabat(std::string("window w.toml --quiet ") + args, d);
    EXPECT_EQ(r.code(), 2) << args;
    EXPECT_NE(r.err.find("an input of this run"), std::string::npos) << args << ": " << r.err;
  }
  EXPECT_EQ(slurp(d / "svalbard-recovery.geojson"), area);
  const Result r = sabat("window w.toml --quiet --members 1000000000000", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("of memory"), std::string::npos) << r.err;
}

// ------------------------------------------------------------- interruptions

TEST(PendingFiles, HandlerRemovesRegisteredFilesAndReraises) {
  const fs::path d = temp_dir("pending");
  const fs::path kept = d / "released.partial-1", gone = d / "pending.partial-1";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    spit(gone, "partial");
    spit(kept, "released");
    sabat::io::register_pending_file(gone);
    const int s = sabat::io::register_pending_file(kept);
    sabat::io::release_pending_file(s);
    ::raise(SIGINT);
    ::_exit(0);  // not reached: the signal's default action ends the process
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_FALSE(fs::exists(gone));
  EXPECT_TRUE(fs::exists(kept));
}

TEST(PendingFiles, SignalDuringTheWriteLeavesOldOutputAndNoPartialFile) {
  const fs::path d = temp_dir("sigwrite");
  spit(d / "f.toml", kFlight);
  spit(d / "e.toml", ensemble_text(kSoundings, 2, 600.0));
  spit(d / "old.h5", "old output");
  spit(d / "old.csv", "old table");
  // The hook raises the signal once the temporary file is complete, just
  // before it would be renamed into place: the worst moment.
  for (int sig : {SIGTERM, SIGINT}) {
    const std::string env = "SABAT_TEST_SIGNAL_WHILE_WRITING=" + std::to_string(sig);
    for (const char* args : {"fly f.toml -q -o old.h5", "fly f.toml -q --csv old.csv",
                             "ensemble e.toml --quiet -o old.h5"}) {
      const Result r = sabat(args, d, env);
      EXPECT_EQ(r.signal(), sig) << args;
      EXPECT_EQ(slurp(d / "old.h5"), "old output") << args;
      EXPECT_EQ(slurp(d / "old.csv"), "old table") << args;
      EXPECT_TRUE(partial_files(d).empty()) << args;
    }
  }
}

TEST(PendingFiles, TerminatedRunKeepsOldOutput) {
  const fs::path d = temp_dir("sigrun");
  // Long enough (10 h flights, 4000 members, about a minute) that it is
  // still running when the signal comes; it is stopped after 0.7 s.
  spit(d / "e.toml", ensemble_text(kSoundings, 4000, 36000.0));
  spit(d / "old.h5", "old output");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::chdir(d.c_str());
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execl(SABAT_BINARY, SABAT_BINARY, "ensemble", "e.toml", "--quiet", "--threads", "1", "-o",
            "old.h5", nullptr);
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ::kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before the signal";
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_EQ(slurp(d / "old.h5"), "old output");
  EXPECT_TRUE(partial_files(d).empty());
}

// --------------------------------------------------- resources before the run

TEST(RunChecks, MemoryEstimateRefusesBeforeAnyFlight) {
  const fs::path d = temp_dir("memory");
  spit(d / "e.toml", ensemble_text(kSoundings, 2, 600.0));
  const auto t0 = std::chrono::steady_clock::now();
  Result r = sabat("ensemble e.toml --quiet --members 1000000000000", d);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.code(), 2) << r.err;
  EXPECT_NE(r.err.find("members"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("of memory"), std::string::npos) << r.err;
  // 10^12 members x 11 grid points x 8 bytes x 2 (run + statistics) alone is
  // 176 TB: the estimate says TB or PB.
  EXPECT_TRUE(r.err.find(" TB") != std::string::npos || r.err.find(" PB") != std::string::npos)
      << r.err;
  EXPECT_LT(s, 5.0);  // refused up front, not after allocating
  EXPECT_FALSE(fs::exists(d / "e.h5"));

  std::string flight = kFlight;
  flight.replace(flight.find("output_interval_s = 10.0"), 24, "output_interval_s = 1e-9");
  spit(d / "f.toml", flight);
  r = sabat("fly f.toml -q", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("integrator.output_interval_s"), std::string::npos) << r.err;

  // The limit is an option: 2 members need a few hundred kB, not 1 kB.
  r = sabat("ensemble e.toml --quiet --max-memory 0.000001", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("--max-memory"), std::string::npos) << r.err;
  EXPECT_EQ(sabat("ensemble e.toml --quiet --max-memory 1", d).code(), 0);
}

// The limit in the files: [run] max_memory_gb of a flight or an ensemble
// (and so of a window, whose ensemble part it is); --max-memory overrides it.
namespace {
//! A window of n candidates (one every `step_h` from 2019-12-01), 2 members,
//! 121 grid points: the configuration whose memory was measured.
sabat::window::WindowConfig many_candidates(double step_h, int n) {
  const std::string text =
      "name = \"many\"\nmembers = 2\nseed = 1\nflight = \"" + std::string(SABAT_SOURCE_DIR) +
      "/ensembles/isa-per-axis.toml\"\n[soundings]\nfolder = \"" + kSoundings +
      "\"\nhours = [12]\n[statistics]\ngrid_step_s = 60.0\n[candidates]\n"
      "from = \"2019-12-01T00:00:00Z\"\nto = \"" +
      sabat::iso8601(sabat::unix_time(2019, 12, 1, 0) + (n - 1) * step_h * 3600.0) +
      "\"\nstep_h = " + std::to_string(step_h) +
      "\nsounding_tolerance_h = 24\n[mission]\nmin_float_altitude_m = 30000.0\n"
      "min_float_duration_s = 600.0\nflight_time_s = 3600.0\ndescent_allowance_s = 3600.0\n"
      "[[uncertain]]\nname = \"gas.free_lift\"\ndistribution = \"uniform\"\nmin = 0.12\n"
      "max = 0.2\n";
  return sabat::window::parse_window_toml(text, "w.toml", SABAT_SOURCE_DIR);
}
}  // namespace

// A window holds every candidate's statistics and its part of the output
// (assembled in memory) until the end: the estimate counts them. Measured
// (sabat window, 1 thread, /usr/bin/time): 501 candidates x 2 members
// peaked at 177 MB, 2 001 at 498 MB; the estimate must cover both, within
// 1.6 times. 10^4 candidates (which reached 2.2 GB when the estimate said
// 0.002 GB) are refused at --max-memory 0.2, 10^5 at 1 GB; a resume counts
// the checkpoint read back besides; both are accepted with room.
TEST(RunChecks, WindowEstimateCoversEveryCandidate) {
  namespace io = sabat::io;
  for (const auto& [n, measured] : {std::pair{501, 176.7e6}, std::pair{2001, 498.4e6}}) {
    const auto cfg = many_candidates(0.048, n);
    ASSERT_EQ(cfg.candidates.times_unix.size(), static_cast<std::size_t>(n));
    const double e = io::estimate_window_memory(cfg, 1, false).bytes;
    EXPECT_GE(e, measured) << n;
    EXPECT_LE(e, 1.6 * measured) << n;
  }
  const auto c4 = many_candidates(1.0, 10000), c5 = many_candidates(0.1, 100000);
  ASSERT_EQ(c5.candidates.times_unix.size(), 100000u);
  const io::MemoryEstimate e4 = io::estimate_window_memory(c4, 2, false);
  EXPECT_GE(e4.bytes, 2.2e9);
  EXPECT_EQ(e4.driver_key, "candidates");
  EXPECT_THROW(io::check_memory(e4, "w.toml", 0.2e9), sabat::InputError);
  EXPECT_NO_THROW(io::check_memory(e4, "w.toml", 4e9));
  const io::MemoryEstimate e5 = io::estimate_window_memory(c5, 2, false);
  const io::MemoryEstimate r5 = io::estimate_window_memory(c5, 2, true);
  EXPECT_THROW(io::check_memory(e5, "w.toml", 1e9), sabat::InputError);
  EXPECT_GT(r5.bytes, e5.bytes);
  EXPECT_NO_THROW(io::check_memory(r5, "w.toml", 40e9));
  try {
    io::check_memory(e5, "w.toml", 1e9);
  } catch (const sabat::InputError& x) {
    EXPECT_NE(std::string(x.what()).find("w.toml: candidates: 100000 candidates"),
              std::string::npos)
        << x.what();
  }
}

TEST(RunChecks, MemoryLimitFromTheRunTable) {
  const fs::path d = temp_dir("memory-key");
  // 2 members need a few hundred kB (MemoryEstimatesCountTheGrowingArrays):
  // 1 kB is too little, 1 GB enough.
  spit(d / "e.toml", ensemble_text(kSoundings, 2, 600.0) + "[run]\nmax_memory_gb = 0.000001\n");
  Result r = sabat("ensemble e.toml --quiet", d);
  EXPECT_EQ(r.code(), 2) << r.err;
  EXPECT_NE(r.err.find("run.max_memory_gb"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("limit of 1e-06 GB"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "e.h5"));
  EXPECT_EQ(sabat("ensemble e.toml --quiet --max-memory 1", d).code(), 0);

  // A flight's [run]: 3608 samples of 144 B are 520 kB, above 1 kB.
  spit(d / "f.toml", std::string(kFlight) + "[run]\nmax_memory_gb = 0.000001\n");
  r = sabat("fly f.toml -q", d);
  EXPECT_EQ(r.code(), 2) << r.err;
  EXPECT_NE(r.err.find("run.max_memory_gb"), std::string::npos) << r.err;
  EXPECT_EQ(sabat("fly f.toml -q --max-memory 1", d).code(), 0);

  // Out of bounds (0, 1e5]: an input error naming the key and the value.
  spit(d / "bad.toml", std::string(kFlight) + "[run]\nmax_memory_gb = 0.0\n");
  r = sabat("fly bad.toml -q", d);
  EXPECT_EQ(r.code(), 2) << r.err;
  EXPECT_NE(r.err.find("max_memory_gb = 0"), std::string::npos) << r.err;
  spit(d / "bad-e.toml", ensemble_text(kSoundings, 2, 600.0) + "[run]\nmax_memory_gb = 1e6\n");
  r = sabat("ensemble bad-e.toml --quiet", d);
  EXPECT_EQ(r.code(), 2) << r.err;
  EXPECT_NE(r.err.find("max_memory_gb = 1000000"), std::string::npos) << r.err;
  // An ensemble file's [run] replaces its flight's.
  std::string both = ensemble_text(kSoundings, 2, 600.0);
  both.replace(both.find("[flight.balloon]"), 0, "[flight.run]\nmax_memory_gb = 5.0\n");
  const sabat::ensemble::EnsembleConfig c =
      sabat::ensemble::parse_ensemble_toml(both + "[run]\nmax_memory_gb = 2.0\n", "e.toml", ".");
  EXPECT_EQ(c.flight.run.max_memory_gb, 2.0);
  EXPECT_EQ(sabat::ensemble::parse_ensemble_toml(both, "e.toml", ".").flight.run.max_memory_gb,
            5.0);
}

TEST(RunChecks, MemoryEstimatesCountTheGrowingArrays) {
  // By hand, for 1000 members of 1 h on a 60 s grid (61 points), one
  // sampled parameter, no tracks, 2 threads:
  //   grids      1000 x 61 x 2 floats x 4 B (run, in memory: 488 000 B < 8 MiB)
  //              + 1000 x 61 x 4 B (the statistics' block of one series) = 732 000 B
  //   records    1000 x (sizeof(MemberRecord) + 128 + 8)
  //   trajectory 2 x (61 + 8) samples x 18 doubles x 8 B               =  19 872 B
  std::string text = ensemble_text(kSoundings, 1000, 3600.0);
  const sabat::ensemble::EnsembleConfig c =
      sabat::ensemble::parse_ensemble_toml(text, "e.toml", ".");
  const double records = 1000.0 * (sizeof(sabat::ensemble::MemberRecord) + 128 + 8);
  const sabat::io::MemoryEstimate e = sabat::io::estimate_ensemble_memory(c, 2, false);
  EXPECT_DOUBLE_EQ(e.bytes, 732000.0 + records + 19872.0);
  EXPECT_EQ(e.driver_key, "members");
  // A resume holds the checkpoint's members beside the run's: their grids once more.
  EXPECT_DOUBLE_EQ(sabat::io::estimate_ensemble_memory(c, 2, true).bytes,
                   732000.0 + 488000.0 + 2 * records + 19872.0);
  // 100 000 members: the grids (48.8 MB) go to the scratch file; the
  // statistics hold one block of 8 MiB.
  const sabat::ensemble::EnsembleConfig big = sabat::ensemble::parse_ensemble_toml(
      ensemble_text(kSoundings, 100000, 3600.0), "e.toml", ".");
  EXPECT_DOUBLE_EQ(sabat::io::estimate_ensemble_memory(big, 2, false).bytes,
                   8388608.0 + 100.0 * records + 19872.0);
  // One flight: as many samples as Trajectory::reserve asks for, 144 B each.
  sabat::flight::FlightConfig f;
  f.termination.max_flight_time_s = 36000.0;
  f.integrator.output_interval_s = 10.0;
  EXPECT_DOUBLE_EQ(sabat::io::estimate_flight_memory(f, false).bytes, (3600.0 + 8.0) * 144.0);
  EXPECT_THROW(sabat::io::check_memory(sabat::io::estimate_flight_memory(f, false), "f.toml", 1e5),
               sabat::InputError);
  EXPECT_NO_THROW(
      sabat::io::check_memory(sabat::io::estimate_flight_memory(f, false), "f.toml", 1e7));
}

TEST(RunChecks, UnwritableFolderIsFoundBeforeTheFlights) {
  const fs::path d = temp_dir("unwritable");
  spit(d / "e.toml", ensemble_text(kSoundings, 40, 36000.0));
  spit(d / "f.toml", kFlight);
  // /proc refuses new files even to root; a failure after the flights
  // would be exit 1 ("run failed"), found before them it is exit 2.
  for (const std::string& args : {"ensemble " + (d / "e.toml").string() + " --quiet -o /proc/e.h5",
                                  "fly " + (d / "f.toml").string() + " -q --csv /proc/f.csv"}) {
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = sabat(args, d);
    EXPECT_EQ(r.code(), 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("not writable"), std::string::npos) << r.err;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  }
  // The default output (no -o) lands in the working folder: checked as well.
  const Result r = sabat("ensemble " + (d / "e.toml").string() + " --quiet", "/proc");
  EXPECT_EQ(r.code(), 2) << r.err;
  EXPECT_NE(r.err.find("output e.h5"), std::string::npos) << r.err;
}

// ------------------------------------------------------------ export values

// Overwrites element k of a 1-D double dataset of an HDF5 file.
void poke(const fs::path& file, const char* dataset, std::size_t k, double value) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t ds = H5Dopen2(f, dataset, H5P_DEFAULT);
  ASSERT_GE(ds, 0);
  const hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  std::vector<double> v(n);
  H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  v.at(k) = value;
  H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(f);
}

TEST(ExportChecks, NegativeMaxTracksIsRefused) {
  const fs::path d = temp_dir("maxtracks");
  spit(d / "f.toml", kFlight);
  ASSERT_EQ(sabat("fly f.toml -q -o x.h5", d).code(), 0);
  const Result r = sabat("export x.h5 --kml x.kml --max-tracks -1", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("--max-tracks"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "x.kml"));
}

TEST(ExportChecks, NonFinitePointsAreLeftOutAndCounted) {
  const fs::path d = temp_dir("nan");
  spit(d / "f.toml", kFlight);
  ASSERT_EQ(sabat("fly f.toml -q -o x.h5", d).code(), 0);
  poke(d / "x.h5", "/trajectory/latitude", 5, std::nan(""));
  poke(d / "x.h5", "/events/longitude", 1, std::nan(""));  // an event other than the launch
  const Result r = sabat("export x.h5 --kml x.kml --geojson x.geojson", d);
  ASSERT_EQ(r.code(), 0) << r.err;
  EXPECT_NE(r.err.find("2 point(s) without finite coordinates"), std::string::npos) << r.err;
  const std::string kml = slurp(d / "x.kml"), geo = slurp(d / "x.geojson");
  for (const char* bad : {"nan", "NaN", "inf"}) EXPECT_EQ(kml.find(bad), std::string::npos) << bad;
  EXPECT_EQ(geo.find("null"), std::string::npos);  // nlohmann writes NaN as null
  EXPECT_EQ(geo.find("NaN"), std::string::npos);
}

TEST(ExportChecks, CsvColumnOfTheWrongLengthIsAnError) {
  const fs::path d = temp_dir("csvlen");
  spit(d / "f.toml", kFlight);
  ASSERT_EQ(sabat("fly f.toml -q -o x.h5", d).code(), 0);
  {
    const hid_t f = H5Fopen((d / "x.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    ASSERT_GE(H5Ldelete(f, "/trajectory/cd", H5P_DEFAULT), 0);
    const hsize_t n = 3;
    const double v[3] = {1, 2, 3};
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t ds = H5Dcreate2(f, "/trajectory/cd", H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(ds);
    H5Sclose(space);
    H5Fclose(f);
  }
  const Result r = sabat("export x.h5 --csv x.csv", d);
  EXPECT_EQ(r.code(), 2);
  EXPECT_NE(r.err.find("/trajectory/cd has 3 values, expected 61"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "x.csv"));
}

}  // namespace
