// Reading JSON with errors that name the offending field ("sensors[1].fx: ...").
// Internal to the loaders; nlohmann types do not leave cpp/.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace voxmocap::json_util {

using Json = nlohmann::json;

// Parses text; a syntax error becomes std::invalid_argument with `what` and the position.
Json Parse(const std::string& text, const std::string& what);

const Json& Require(const Json& object, const std::string& key, const std::string& where);
void RequireObject(const Json& value, const std::string& where);
double Number(const Json& object, const std::string& key, const std::string& where);
double FiniteNumber(const Json& object, const std::string& key, const std::string& where);
int Integer(const Json& object, const std::string& key, const std::string& where);
// Whether value is an integer in [lo, hi] (unsigned JSON integers above INT64_MAX are not).
bool InRange(const Json& value, int64_t lo, int64_t hi);
std::string String(const Json& object, const std::string& key, const std::string& where);

}  // namespace voxmocap::json_util

namespace voxmocap {
struct Intrinsics;
// The JSON object forms of the core types, shared by the loaders that nest them.
Intrinsics IntrinsicsFromJsonObject(const json_util::Json& j, const std::string& where);
json_util::Json IntrinsicsToJsonObject(const Intrinsics& k);
}  // namespace voxmocap
