#include "sabat/io/pending_files.hpp"

#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace sabat::io {

namespace {

constexpr std::size_t kSlots = 64;
constexpr std::size_t kPathMax = 4096;
constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};

struct Slot {
  std::atomic<bool> active{false};
  bool folder = false;  //!< rmdir() after the files, not unlink()
  char path[kPathMax] = {};
};

Slot g_slots[kSlots];
std::mutex g_mutex;  // serialises registration (not used by the handler)
bool g_installed = false;

extern "C" void remove_pending_and_reraise(int sig) {
  for (Slot& s : g_slots)
    if (s.active.load(std::memory_order_acquire) && !s.folder) ::unlink(s.path);
  for (Slot& s : g_slots)
    if (s.active.load(std::memory_order_acquire) && s.folder) ::rmdir(s.path);
  // SA_RESETHAND restored the default action; SA_NODEFER lets it act now.
  ::raise(sig);
}

void install_handlers() {
  for (int sig : kSignals) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;
    struct sigaction sa {};
    sa.sa_handler = remove_pending_and_reraise;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND | SA_NODEFER;
    ::sigaction(sig, &sa, nullptr);
  }
}

}  // namespace

namespace {

int register_pending(const std::filesystem::path& path, bool folder) {
  const std::string p = std::filesystem::absolute(path).string();
  if (p.size() + 1 > kPathMax) return -1;
  const std::lock_guard<std::mutex> lock(g_mutex);
  if (!g_installed) {
    install_handlers();
    g_installed = true;
  }
  for (std::size_t i = 0; i < kSlots; ++i) {
    Slot& s = g_slots[i];
    if (s.active.load(std::memory_order_relaxed)) continue;
    std::memcpy(s.path, p.c_str(), p.size() + 1);
    s.folder = folder;
    s.active.store(true, std::memory_order_release);
    return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

int register_pending_file(const std::filesystem::path& path) {
  return register_pending(path, /*folder=*/false);
}

int register_pending_folder(const std::filesystem::path& path) {
  return register_pending(path, /*folder=*/true);
}

void release_pending_file(int slot) {
  if (slot < 0 || static_cast<std::size_t>(slot) >= kSlots) return;
  const std::lock_guard<std::mutex> lock(g_mutex);
  g_slots[slot].active.store(false, std::memory_order_release);
}

void pending_file_test_point() {
  const char* v = std::getenv("SABAT_TEST_SIGNAL_WHILE_WRITING");
  if (v == nullptr || *v == '\0') return;
  const int sig = std::atoi(v);
  if (sig > 0) ::raise(sig);
}

}  // namespace sabat::io
