// Test sizes: full by default; VOXMOCAP_TEST_REDUCED=1 (the sanitizer runs, tools/sanitize.sh
// and tools/tsan.sh) gives the slowest tests fewer cases and smaller scenes, still covering
// every code path they cover at full size.
#pragma once

#include <cstdlib>
#include <cstring>

namespace voxmocap::testing {

inline bool ReducedTestSizes() {
  const char* v = std::getenv("VOXMOCAP_TEST_REDUCED");
  return v != nullptr && *v != '\0' && std::strcmp(v, "0") != 0;
}

}  // namespace voxmocap::testing
