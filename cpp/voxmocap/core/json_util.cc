#include "voxmocap/core/json_util.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include "voxmocap/core/check.h"

namespace voxmocap::json_util {

Json Parse(const std::string& text, const std::string& what) {
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    // NaN and Infinity are not JSON; they land here too, with their byte position. So does a
    // number too large for a double (out_of_range, not parse_error: found by fuzz_rig).
    throw std::invalid_argument(what + ": not valid JSON (" + e.what() + ")");
  }
}

void RequireObject(const Json& value, const std::string& where) {
  VOXMOCAP_CHECK(value.is_object(), where << ": expected a JSON object, got " << value.type_name());
}

const Json& Require(const Json& object, const std::string& key, const std::string& where) {
  RequireObject(object, where);
  auto it = object.find(key);
  VOXMOCAP_CHECK(it != object.end(), where << ": missing key '" << key << "'");
  return *it;
}

double Number(const Json& object, const std::string& key, const std::string& where) {
  const Json& value = Require(object, key, where);
  VOXMOCAP_CHECK(value.is_number(),
                 where << "." << key << ": expected a number, got " << value.type_name());
  return value.get<double>();
}

double FiniteNumber(const Json& object, const std::string& key, const std::string& where) {
  double value = Number(object, key, where);
  VOXMOCAP_CHECK(std::isfinite(value), where << "." << key << ": must be finite, got " << value);
  return value;
}

int Integer(const Json& object, const std::string& key, const std::string& where) {
  const Json& value = Require(object, key, where);
  VOXMOCAP_CHECK(value.is_number_integer(),
                 where << "." << key << ": expected an integer, got " << value.dump());
  // get<int>() wraps: 2^32 + 640 would read as 640.
  VOXMOCAP_CHECK(InRange(value, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()),
                 where << "." << key << ": " << value.dump() << " is out of range");
  return value.get<int>();
}

bool InRange(const Json& value, int64_t lo, int64_t hi) {
  if (value.is_number_unsigned()) {
    const uint64_t u = value.get<uint64_t>();
    return hi >= 0 && u <= static_cast<uint64_t>(hi) && static_cast<int64_t>(u) >= lo;
  }
  if (!value.is_number_integer()) return false;
  const int64_t v = value.get<int64_t>();
  return v >= lo && v <= hi;
}

std::string String(const Json& object, const std::string& key, const std::string& where) {
  const Json& value = Require(object, key, where);
  VOXMOCAP_CHECK(value.is_string(),
                 where << "." << key << ": expected a string, got " << value.type_name());
  return value.get<std::string>();
}

}  // namespace voxmocap::json_util
