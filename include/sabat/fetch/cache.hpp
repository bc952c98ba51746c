#pragma once
// The download cache of `sabat fetch`: complete files only, written
// atomically, described by a manifest (DIR/manifest.json: source, URL,
// cycle, fields, region, bytes, SHA-256, when stored and last used). A
// request whose description matches a record, and whose file is there with
// that size and checksum, is served from the cache without a download. Above
// the size limit the least recently used files are evicted first.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace sabat::fetch {

struct CacheRecord {
  std::string source;  //!< "gfs", "gefs", "ecmwf", ... ("gfs-index" for index files)
  std::string url;     //!< the URL(s) the bytes came from
  std::string cycle;   //!< "2011-01-10T12Z" (or a date for soundings)
  std::string fields;  //!< what was taken from the URL (messages, ranges)
  std::string region;  //!< "N,W,S,E" or empty
  std::string name;    //!< file name (the output's)
  // Filled by the cache:
  std::string file;  //!< path relative to the cache folder
  std::uint64_t bytes = 0;
  std::string sha256;  //!< hex
  std::int64_t stored_unix = 0;
  std::int64_t used_unix = 0;
  //! The identity of the request: SHA-256 of source, URL, cycle, fields,
  //! region and name.
  std::string key() const;
};

class Cache {
 public:
  //! Creates the folder when missing (RunError naming it on failure).
  //! max_bytes: the size limit (0: no limit).
  Cache(std::filesystem::path dir, std::uint64_t max_bytes);

  //! The cached file of a request with this description, when its record
  //! and file (size and checksum checked) are there; its last use is
  //! recorded. A record whose file is missing or damaged is dropped.
  std::optional<std::filesystem::path> find(const CacheRecord& want);
  //! Stores `data` (complete, checked by the caller) under a new record,
  //! atomically, then evicts least recently used files above the limit (never
  //! the one just stored). Returns its path.
  std::filesystem::path store(CacheRecord record, const std::string& data);
  //! The manifest's records (newest last).
  std::vector<CacheRecord> records() const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::vector<CacheRecord> load() const;
  void save(const std::vector<CacheRecord>& records) const;
  std::filesystem::path dir_;
  std::uint64_t max_bytes_;
};

//! Hex SHA-256 (OpenSSL EVP) of bytes / of a file's content.
std::string sha256_hex(const std::string& data);
std::string sha256_file(const std::filesystem::path& file);
//! $XDG_CACHE_HOME/sabat, else $HOME/.cache/sabat.
std::filesystem::path default_cache_dir();

}  // namespace sabat::fetch
