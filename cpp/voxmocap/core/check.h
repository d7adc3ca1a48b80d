// Input checks that throw instead of aborting.
//
// Everything Python can reach must fail with an exception, never abort the process:
// VOXMOCAP_CHECK throws std::invalid_argument (Python: ValueError) for bad input,
// VOXMOCAP_CHECK_IO throws std::runtime_error (Python: RuntimeError) for I/O and device faults.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace voxmocap {

namespace detail {
// Builds the message lazily, so a passing check costs only the condition.
class MessageBuilder {
 public:
  template <typename T>
  MessageBuilder& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }
  std::string str() const { return stream_.str(); }

 private:
  std::ostringstream stream_;
};
}  // namespace detail

}  // namespace voxmocap

#define VOXMOCAP_CHECK(condition, message)                                   \
  do {                                                                       \
    if (!(condition)) {                                                      \
      throw std::invalid_argument(                                           \
          (::voxmocap::detail::MessageBuilder() << message).str());          \
    }                                                                        \
  } while (0)

#define VOXMOCAP_CHECK_IO(condition, message)                                \
  do {                                                                       \
    if (!(condition)) {                                                      \
      throw std::runtime_error(                                              \
          (::voxmocap::detail::MessageBuilder() << message).str());          \
    }                                                                        \
  } while (0)
