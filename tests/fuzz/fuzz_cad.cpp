// libFuzzer target: cad (see targets.hpp).
#include "targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return klimt::fuzz::one_input(klimt::fuzz::cad, data, size);
}
