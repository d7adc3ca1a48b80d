// Test sizes: full by default; VOXMOCAP_TEST_REDUCED=1 (the sanitizer runs, tools/sanitize.sh
// and tools/tsan.sh) gives the slowest tests fewer cases and smaller scenes, still covering
// every code path they cover at full size.
//
// Test time scale: VOXMOCAP_TEST_TIME_SCALE=S (> 1; tools/sanitize.sh sets it) stretches the
// wall-clock pacing of the real-time tests by S: sensors deliver S times slower and every
// timeout, delay and duration the test sets is S times longer, so that what is tested (which
// frames arrive, which sensor is lost when) is the same under an instrumented build that
// processes frames several times slower. Default 1: normal runs are as strict as ever.
#pragma once

#include <cstdlib>
#include <cstring>

namespace voxmocap::testing {

inline bool ReducedTestSizes() {
  const char* v = std::getenv("VOXMOCAP_TEST_REDUCED");
  return v != nullptr && *v != '\0' && std::strcmp(v, "0") != 0;
}

inline double TestTimeScale() {
  const char* v = std::getenv("VOXMOCAP_TEST_TIME_SCALE");
  if (v == nullptr || *v == '\0') return 1.0;
  const double s = std::strtod(v, nullptr);
  return s > 1.0 ? s : 1.0;
}

// A wall-clock duration in ms, stretched by the test time scale.
inline int ScaledMs(int ms) { return static_cast<int>(ms * TestTimeScale() + 0.5); }

}  // namespace voxmocap::testing
