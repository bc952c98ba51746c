#pragma once
// Line-preserving views of a TOML file's text, for the readers of file kinds
// that embed another (a window file holds an ensemble file, a campaign file a
// window file). Private to the library (toml++ stays out of include/sabat).
#include <toml++/toml.h>

#include <initializer_list>
#include <string>

namespace sabat::io {

//! `text` with the lines of the named top-level tables of `tbl` (parsed from
//! it) blanked, so that the reader of the rest reports the file's own line
//! numbers.
std::string without_tables(const std::string& text, const toml::table& tbl,
                           std::initializer_list<const char*> names);

}  // namespace sabat::io
