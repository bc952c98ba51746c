#include "sabat/numerics/switch.hpp"

namespace sabat::numerics {

std::string_view build_mode() {
  return kFastNumerics ? "fast" : "library";
}

}  // namespace sabat::numerics
