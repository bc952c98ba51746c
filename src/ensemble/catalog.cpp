#include "sabat/ensemble/catalog.hpp"

#include <fmt/format.h>
#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <system_error>

#include "sabat/atmosphere/readers.hpp"
#include "sabat/core/error.hpp"
#include "sabat/core/keys.hpp"
#include "sabat/core/time.hpp"

namespace sabat::ensemble {

namespace {
bool in_list(const std::vector<int>& list, int v) {
  return list.empty() || std::find(list.begin(), list.end(), v) != list.end();
}

// "soundings.folder", "soundings.glob" or "soundings.file": the key of the source.
std::string source_key(SoundingSourceKind k) {
  return "soundings." + std::string(enum_name(kSoundingSourceKinds, k));
}

//! The regular files of a folder (matching the fnmatch pattern when not
//! empty), without throwing: an entry whose type cannot be found (a symlink
//! loop, a dangling link, no permission) is skipped with a warning, as is an
//! entry that is neither a regular file nor a folder.
void list_folder(const std::filesystem::path& dir, const std::string& pattern,
                 std::vector<std::filesystem::path>& files, std::vector<std::string>& warnings) {
  std::error_code ec;
  std::filesystem::directory_iterator it(dir, ec), end;
  if (ec) {
    warnings.push_back(fmt::format("cannot list {}: {}", dir.string(), ec.message()));
    return;
  }
  for (; it != end; it.increment(ec)) {
    if (ec) {
      warnings.push_back(fmt::format("stopped listing {}: {}", dir.string(), ec.message()));
      break;
    }
    const std::filesystem::path& p = it->path();
    if (!pattern.empty() && fnmatch(pattern.c_str(), p.filename().string().c_str(), 0) != 0)
      continue;
    std::error_code te;
    const std::filesystem::file_status st = std::filesystem::status(p, te);
    if (te) {
      warnings.push_back(fmt::format("skipping {}: {}", p.string(), te.message()));
    } else if (std::filesystem::is_regular_file(st)) {
      files.push_back(p);
    } else if (!std::filesystem::is_directory(st)) {
      warnings.push_back(fmt::format("skipping {}: not a regular file", p.string()));
    }
  }
}

std::string list_text(const std::vector<int>& v) {
  if (v.empty()) return "any";
  return fmt::format("[{}]", fmt::join(v, ", "));
}
}  // namespace

bool selected(const SoundingSelection& s, double time_unix) {
  if (!std::isfinite(time_unix)) return false;
  const CivilTime c = civil_time(time_unix);
  return in_list(s.years, c.year) && in_list(s.months, c.month) && in_list(s.days, c.day) &&
         in_list(s.hours, c.hour);
}

std::vector<SoundingDate> resolve_soundings(const SoundingSelection& s,
                                            const std::string& ensemble_file,
                                            std::vector<std::string>& warnings,
                                            std::vector<SoundingDate>* all_timed) {
  const std::string key = source_key(s.kind);
  auto fail = [&](const std::string& what) -> void {
    throw InputError(fmt::format("{}: {} = \"{}\" ({}): {}", ensemble_file, key, s.path_text,
                                 s.path.string(), what));
  };
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  switch (s.kind) {
    case SoundingSourceKind::Folder: {
      if (!std::filesystem::is_directory(s.path, ec)) fail("no such folder");
      list_folder(s.path, "", files, warnings);
      break;
    }
    case SoundingSourceKind::Glob: {
      const std::filesystem::path dir = s.path.parent_path().empty() ? "." : s.path.parent_path();
      const std::string pattern = s.path.filename().string();
      if (dir.string().find_first_of("*?[") != std::string::npos)
        fail("wildcards are allowed in the file name only");
      if (!std::filesystem::is_directory(dir, ec)) fail("no such folder " + dir.string());
      list_folder(dir, pattern, files, warnings);
      if (files.empty()) fail("matches no file");
      break;
    }
    case SoundingSourceKind::File:
      if (!std::filesystem::is_regular_file(s.path, ec)) fail("no such file");
      files.push_back(s.path);
      break;
  }
  std::sort(files.begin(), files.end());
  std::vector<atmosphere::SoundingIndexEntry> all;
  for (const auto& f : files) {
    try {
      auto entries = atmosphere::index_sounding_file(f);
      all.insert(all.end(), entries.begin(), entries.end());
    } catch (const InputError& e) {
      // In a folder, a file that is not a sounding is skipped; a named file must be one.
      if (s.kind == SoundingSourceKind::File) throw;
      warnings.push_back(fmt::format("skipping {}: {}", f.string(), e.what()));
    } catch (const std::filesystem::filesystem_error& e) {
      // The file vanished or changed type since it was listed.
      if (s.kind == SoundingSourceKind::File) fail(e.code().message());
      warnings.push_back(fmt::format("skipping {}: {}", f.string(), e.code().message()));
    }
  }
  std::size_t timed = 0;
  double t_min = INFINITY, t_max = -INFINITY;
  std::vector<SoundingDate> out;
  for (const auto& e : all) {
    if (!std::isfinite(e.time_unix)) {
      warnings.push_back(
          fmt::format("skipping a sounding of {} without a nominal time", e.file.string()));
      continue;
    }
    ++timed;
    t_min = std::min(t_min, e.time_unix);
    t_max = std::max(t_max, e.time_unix);
    if (selected(s, e.time_unix)) out.push_back(SoundingDate{e.file, e.time_unix, e.station_id});
    if (all_timed) all_timed->push_back(SoundingDate{e.file, e.time_unix, e.station_id});
  }
  if (timed == 0)
    fail(fmt::format("holds no usable sounding ({} file(s) looked at)", files.size()));
  if (out.empty())
    fail(fmt::format(
        "the date selection (years {}, months {}, days {}, hours {}) matches none of the {} "
        "soundings, which span {} to {}",
        list_text(s.years), list_text(s.months), list_text(s.days), list_text(s.hours), timed,
        iso8601(t_min), iso8601(t_max)));
  const auto by_time = [](const SoundingDate& a, const SoundingDate& b) {
    return a.time_unix != b.time_unix ? a.time_unix < b.time_unix : a.file < b.file;
  };
  std::sort(out.begin(), out.end(), by_time);
  if (all_timed) std::sort(all_timed->begin(), all_timed->end(), by_time);
  return out;
}

}  // namespace sabat::ensemble
