#include "simxtion_config.h"

#include <fstream>
#include <sstream>

#include "voxmocap/core/check.h"
#include "voxmocap/core/json_util.h"

namespace voxmocap::simxtion {

using json_util::Json;

namespace {

std::set<int> IntSet(const Json& j, const std::string& where) {
  VOXMOCAP_CHECK(j.is_array(), where << ": expected an array of frame numbers");
  std::set<int> out;
  for (const Json& v : j) {
    VOXMOCAP_CHECK(v.is_number_integer() && v.get<int>() >= 0, where << ": expected frame numbers >= 0");
    out.insert(v.get<int>());
  }
  return out;
}

int OptionalInt(const Json& j, const std::string& key, int fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  return json_util::Integer(j, key, where);
}

SensorFaults FaultsFromJson(const Json& j, const std::string& where) {
  json_util::RequireObject(j, where);
  static const std::set<std::string> known = {
      "disconnect_after_frames", "reconnect_after_ms",      "stall_at_frame", "stall_ms",
      "corrupt_frames",          "timestamp_jitter_us",     "repeat_timestamp_frames", "seed"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    VOXMOCAP_CHECK(known.count(it.key()), where << ": unknown fault '" << it.key() << "'");
  }
  SensorFaults f;
  f.disconnect_after_frames = OptionalInt(j, "disconnect_after_frames", -1, where);
  f.reconnect_after_ms = OptionalInt(j, "reconnect_after_ms", -1, where);
  f.stall_at_frame = OptionalInt(j, "stall_at_frame", -1, where);
  f.stall_ms = OptionalInt(j, "stall_ms", 0, where);
  VOXMOCAP_CHECK(f.stall_ms >= 0, where << ".stall_ms: must be >= 0");
  if (j.contains("corrupt_frames")) f.corrupt_frames = IntSet(j["corrupt_frames"], where + ".corrupt_frames");
  if (j.contains("repeat_timestamp_frames")) {
    f.repeat_timestamp_frames = IntSet(j["repeat_timestamp_frames"], where + ".repeat_timestamp_frames");
  }
  f.timestamp_jitter_us = OptionalInt(j, "timestamp_jitter_us", 0, where);
  VOXMOCAP_CHECK(f.timestamp_jitter_us >= 0, where << ".timestamp_jitter_us: must be >= 0");
  f.seed = static_cast<uint64_t>(OptionalInt(j, "seed", 0, where));
  return f;
}

}  // namespace

Config Config::Load(const std::string& path) {
  std::ifstream in(path);
  VOXMOCAP_CHECK(in.good(), path << ": cannot open the simulated Xtion configuration");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const Json j = json_util::Parse(buffer.str(), path);
  json_util::RequireObject(j, path);
  Config c;
  c.dataset = json_util::String(j, "dataset", path);
  if (!c.dataset.empty() && c.dataset[0] != '/') {
    const size_t slash = path.rfind('/');
    if (slash != std::string::npos) c.dataset = path.substr(0, slash + 1) + c.dataset;
  }
  if (j.contains("sequence")) c.sequence = json_util::String(j, "sequence", path);
  if (j.contains("pacing")) {
    const std::string pacing = json_util::String(j, "pacing", path);
    if (pacing == "realtime") {
      c.pacing = Pacing::kRealtime;
    } else if (pacing == "fastest") {
      c.pacing = Pacing::kFastest;
    } else if (pacing == "manual") {
      c.pacing = Pacing::kManual;
    } else {
      VOXMOCAP_CHECK(false, path << ".pacing: expected realtime, fastest or manual, got '" << pacing << "'");
    }
  }
  if (j.contains("speed")) c.speed = json_util::FiniteNumber(j, "speed", path);
  VOXMOCAP_CHECK(c.speed > 0, path << ".speed: must be > 0");
  if (j.contains("loop")) {
    VOXMOCAP_CHECK(j["loop"].is_boolean(), path << ".loop: expected true or false");
    c.loop = j["loop"].get<bool>();
  }
  if (j.contains("sensors")) {
    VOXMOCAP_CHECK(j["sensors"].is_array(), path << ".sensors: expected an array of names");
    for (const Json& s : j["sensors"]) {
      VOXMOCAP_CHECK(s.is_string(), path << ".sensors: expected an array of names");
      c.sensors.push_back(s.get<std::string>());
    }
  }
  if (j.contains("faults")) {
    const Json& faults = j["faults"];
    json_util::RequireObject(faults, path + ".faults");
    for (auto it = faults.begin(); it != faults.end(); ++it) {
      c.faults[it.key()] = FaultsFromJson(it.value(), path + ".faults." + it.key());
    }
  }
  return c;
}

}  // namespace voxmocap::simxtion
