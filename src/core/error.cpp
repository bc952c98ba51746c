#include "sabat/core/error.hpp"

#include <fmt/format.h>

namespace sabat {

std::string where(const std::string& file, int line) {
  if (line > 0) return fmt::format("{}:{}", file, line);
  return file;
}

}  // namespace sabat
