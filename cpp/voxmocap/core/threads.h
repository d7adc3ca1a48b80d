// Thread counts from users: bounded before OpenMP sees them.
//
// OpenMP starts as many threads as a num_threads clause asks, each with its own stack; a
// count such as 100000 exhausts the address space or the stack inside the runtime and
// crashes the process instead of failing. Every num_threads a user sets goes through
// CheckThreadCount (in the config's Validate) and ResolveThreads (where the region starts).
#pragma once

#include <omp.h>

#include <algorithm>
#include <string>

#include "voxmocap/core/check.h"

namespace voxmocap {

// More threads than this is a configuration error on any machine this runs on.
constexpr int kMaxThreads = 256;

// Throws std::invalid_argument unless 0 <= requested <= kMaxThreads (0 = every core).
inline void CheckThreadCount(int requested, const std::string& what) {
  VOXMOCAP_CHECK(requested >= 0 && requested <= kMaxThreads,
                 what << ": must be in 0.." << kMaxThreads << " (0 = every core), got " << requested);
}

// The threads to run: `requested`, or every core for 0 (at most kMaxThreads).
inline int ResolveThreads(int requested, const std::string& what) {
  CheckThreadCount(requested, what);
  return requested > 0 ? requested : std::clamp(omp_get_max_threads(), 1, kMaxThreads);
}

}  // namespace voxmocap
