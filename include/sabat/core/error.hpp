#pragma once
// Errors that cross the library boundary. The library never calls exit():
// the command-line front end maps these to exit codes (InputError -> 2,
// everything else -> 1).

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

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

//! A non-finite value met inside a flight (a NaN position or time handed to
//! the atmosphere, a state the data cannot describe): the flight ends as a
//! numerical failure with this message (FlightStatus::NumericalFailure),
//! never as a crash; a RunError for the code outside a flight.
class NumericalError : public RunError {
 public:
  using RunError::RunError;
};

//! An error already formatted for the terminal, or already reported by
//! another process of an MPI job (what() empty): the executable prints
//! what() as is when it is not empty, and exits with code().
class ReportedError : public std::runtime_error {
 public:
  ReportedError(int code, const std::string& line) : std::runtime_error(line), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

//! A run stopped on request (RunOptions::cancel): members not yet started
//! were not flown; nothing is returned.
class Cancelled : public RunError {
 public:
  using RunError::RunError;
};

//! "FILE:LINE: what" (LINE omitted when 0).
std::string where(const std::string& file, int line = 0);

//! Text safe to print on a terminal: printable ASCII and well-formed UTF-8
//! (other than control characters) are kept, every other byte becomes \xNN
//! (tab \t, carriage return \r, newline \n). For messages that may carry
//! bytes read from an input file.
std::string printable(std::string_view text);

//! printable() of at most max_bytes of the input, with "..." and the total
//! length when cut: how every message quotes a piece of input.
std::string quote_input(std::string_view text, std::size_t max_bytes = 80);

}  // namespace sabat
