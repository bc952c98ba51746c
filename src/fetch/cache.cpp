#include "sabat/fetch/cache.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <openssl/evp.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "sabat/core/error.hpp"
#include "sabat/io/output_file.hpp"

namespace fs = std::filesystem;

namespace sabat::fetch {

namespace {

class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), &EVP_MD_CTX_free) {
    if (!ctx_ || EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) != 1)
      throw RunError("sha256: EVP_DigestInit_ex failed");
  }
  void update(const char* p, std::size_t n) { EVP_DigestUpdate(ctx_.get(), p, n); }
  std::string hex() {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    EVP_DigestFinal_ex(ctx_.get(), md, &len);
    std::string out;
    for (unsigned int i = 0; i < len; ++i) out += fmt::format("{:02x}", md[i]);
    return out;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
};

//! An exclusive flock on DIR/.lock for the manifest's read-modify-write
//! (two fetches sharing a cache).
class Lock {
 public:
  explicit Lock(const fs::path& dir) {
    fd_ = ::open((dir / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0)
      throw RunError(fmt::format("cache {}: cannot lock {}: {}", dir.string(),
                                 (dir / ".lock").string(), std::strerror(errno)));
  }
  ~Lock() {
    if (fd_ >= 0) ::close(fd_);
  }
  Lock(const Lock&) = delete;
  Lock& operator=(const Lock&) = delete;

 private:
  int fd_ = -1;
};

std::int64_t now_unix() {
  return static_cast<std::int64_t>(std::time(nullptr));
}

nlohmann::json to_json(const CacheRecord& r) {
  return {{"source", r.source},       {"url", r.url},
          {"cycle", r.cycle},         {"fields", r.fields},
          {"region", r.region},       {"name", r.name},
          {"file", r.file},           {"bytes", r.bytes},
          {"sha256", r.sha256},       {"stored_unix", r.stored_unix},
          {"used_unix", r.used_unix}, {"key", r.key()}};
}

}  // namespace

std::string sha256_hex(const std::string& data) {
  Sha256 h;
  h.update(data.data(), data.size());
  return h.hex();
}

std::string sha256_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RunError(fmt::format("cannot read '{}'", file.string()));
  Sha256 h;
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h.update(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  return h.hex();
}

fs::path default_cache_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x != nullptr && *x == '/')
    return fs::path(x) / "sabat";
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0')
    return fs::path(home) / ".cache" / "sabat";
  return fs::temp_directory_path() / "sabat-cache";
}

std::string CacheRecord::key() const {
  return sha256_hex(source + '\n' + url + '\n' + cycle + '\n' + fields + '\n' + region + '\n' +
                    name);
}

Cache::Cache(fs::path dir, std::uint64_t max_bytes) : dir_(std::move(dir)), max_bytes_(max_bytes) {
  std::error_code ec;
  fs::create_directories(dir_ / "data", ec);
  if (ec)
    throw RunError(
        fmt::format("cache {}: cannot create the folder: {}", dir_.string(), ec.message()));
}

std::vector<CacheRecord> Cache::load() const {
  const fs::path manifest = dir_ / "manifest.json";
  std::vector<CacheRecord> out;
  if (!fs::exists(manifest)) return out;
  std::ifstream in(manifest);
  nlohmann::json j;
  try {
    in >> j;
    for (const auto& e : j.at("records")) {
      CacheRecord r;
      r.source = e.at("source").get<std::string>();
      r.url = e.at("url").get<std::string>();
      r.cycle = e.at("cycle").get<std::string>();
      r.fields = e.at("fields").get<std::string>();
      r.region = e.at("region").get<std::string>();
      r.name = e.at("name").get<std::string>();
      r.file = e.at("file").get<std::string>();
      r.bytes = e.at("bytes").get<std::uint64_t>();
      r.sha256 = e.at("sha256").get<std::string>();
      r.stored_unix = e.at("stored_unix").get<std::int64_t>();
      r.used_unix = e.at("used_unix").get<std::int64_t>();
      out.push_back(std::move(r));
    }
  } catch (const std::exception& ex) {
    throw InputError(
        fmt::format("{}: not a sabat cache manifest ({}); remove the cache folder or "
                    "give another --cache",
                    manifest.string(), ex.what()));
  }
  return out;
}

void Cache::save(const std::vector<CacheRecord>& records) const {
  nlohmann::json j;
  j["format"] = "sabat fetch cache 1";
  j["records"] = nlohmann::json::array();
  for (const CacheRecord& r : records) j["records"].push_back(to_json(r));
  io::write_output_text(dir_ / "manifest.json", j.dump(1) + "\n");
}

std::vector<CacheRecord> Cache::records() const {
  Lock lock(dir_);
  return load();
}

std::optional<fs::path> Cache::find(const CacheRecord& want) {
  Lock lock(dir_);
  std::vector<CacheRecord> all = load();
  const std::string key = want.key();
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].key() != key) continue;
    const fs::path file = dir_ / all[i].file;
    std::error_code ec;
    const auto size = fs::file_size(file, ec);
    if (ec || size != all[i].bytes || sha256_file(file) != all[i].sha256) {
      fs::remove(file, ec);
      all.erase(all.begin() + static_cast<std::ptrdiff_t>(i));
      save(all);
      return std::nullopt;
    }
    all[i].used_unix = now_unix();
    save(all);
    return file;
  }
  return std::nullopt;
}

fs::path Cache::store(CacheRecord record, const std::string& data) {
  Lock lock(dir_);
  std::vector<CacheRecord> all = load();
  const std::string key = record.key();
  record.file = "data/" + key.substr(0, 16) + "-" + record.name;
  record.bytes = data.size();
  record.sha256 = sha256_hex(data);
  record.stored_unix = record.used_unix = now_unix();
  io::write_output_text(dir_ / record.file, data);
  all.erase(
      std::remove_if(all.begin(), all.end(), [&](const CacheRecord& r) { return r.key() == key; }),
      all.end());
  all.push_back(record);
  if (max_bytes_ > 0) {
    std::uint64_t total = 0;
    for (const CacheRecord& r : all) total += r.bytes;
    while (total > max_bytes_ && all.size() > 1) {
      // The least recently used record other than the new one (the last).
      auto oldest = std::min_element(
          all.begin(), all.end() - 1,
          [](const CacheRecord& a, const CacheRecord& b) { return a.used_unix < b.used_unix; });
      std::error_code ec;
      fs::remove(dir_ / oldest->file, ec);
      total -= oldest->bytes;
      all.erase(oldest);
    }
  }
  save(all);
  return dir_ / record.file;
}

}  // namespace sabat::fetch
