#pragma once
// Errors that cross the library boundary. The library never calls exit():
// the command-line front end maps these to exit codes (InputError -> 2,
// everything else -> 1).

#include <stdexcept>
#include <string>

namespace sabat {

//! Bad user input: a file, a key or a value that is wrong. The message names
//! where (file, line or key), the value, and what was expected.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! A run that could not complete (numerical failure, I/O failure while
//! writing results, ...).
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! "FILE:LINE: what" (LINE omitted when 0).
std::string where(const std::string& file, int line = 0);

}  // namespace sabat
