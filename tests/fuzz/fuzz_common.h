// What every loader fuzz target asserts: bad input ends in std::invalid_argument or
// std::runtime_error (ValueError / RuntimeError in Python). Anything else escapes to
// libFuzzer and is a crash: another exception type (nlohmann's, std::out_of_range,
// std::bad_alloc), an abort, or a sanitizer report (out of bounds, overflow, leaks,
// allocations beyond -malloc_limit_mb).
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>

#define VOXMOCAP_FUZZ_BORDER(body)             \
  try {                                        \
    body;                                      \
  } catch (const std::invalid_argument&) {     \
  } catch (const std::runtime_error&) {        \
  }
