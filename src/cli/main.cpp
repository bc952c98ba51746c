// sabat command-line front end: parses arguments, calls the library, maps
// errors to exit codes (0 success, 2 usage or input error, 1 run failure).
#include <cstdio>

#include "sabat/core/version.hpp"

int main() {
  std::printf("sabat %s\n", sabat::kVersion);
  return 0;
}
