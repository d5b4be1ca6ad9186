// libFuzzer entry point; the body is shared with the regression replay test (fuzz_targets.hpp).
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  imfphd::fuzz::csv_one_input(data, size);
  return 0;
}
