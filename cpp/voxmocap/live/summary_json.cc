#include "voxmocap/live/summary_json.h"

#include <cmath>

#include <nlohmann/json.hpp>

namespace voxmocap::live {

namespace {

// JSON has no NaN: an unmeasured figure (no line written) is null.
nlohmann::json Figure(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

std::string SummaryToJson(const LiveSummary& s) {
  const LiveStatus& t = s.totals;
  nlohmann::json j;
  j["stop_reason"] = s.stop_reason;
  j["elapsed_s"] = Figure(t.elapsed_s);
  j["frame_sets"] = t.frame_sets;
  j["processed"] = t.processed;
  j["skipped"] = t.skipped;
  j["light_heading"] = t.light_heading;
  j["incomplete"] = t.incomplete;
  j["pipeline_errors"] = t.pipeline_errors;
  j["lines_written"] = t.lines_written;
  j["lines_dropped"] = t.lines_dropped;
  j["outputs_ok"] = s.outputs_ok;
  j["output_fps"] = Figure(t.output_fps);
  j["stage_ms"] = {{"segment", Figure(t.stage_ms.segment)}, {"carve", Figure(t.stage_ms.carve)},
                   {"turn", Figure(t.stage_ms.turn)},       {"classify", Figure(t.stage_ms.classify)},
                   {"joints", Figure(t.stage_ms.joints)},   {"total", Figure(t.stage_ms.total)}};
  j["latency_ms"] = {{"median", Figure(t.latency_median_ms)}, {"p99", Figure(t.latency_p99_ms)},
                     {"max", Figure(s.latency_max_ms)}};
  nlohmann::json sensors = nlohmann::json::array();
  for (size_t i = 0; i < t.sensors.size(); ++i) {
    nlohmann::json e;
    e["name"] = t.sensors[i];
    e["input_fps"] = Figure(i < t.input_fps.size() ? t.input_fps[i] : NAN);
    if (i < s.counters.size()) {
      const capture::SensorCounters& c = s.counters[i];
      e["received"] = c.received;
      e["delivered"] = c.delivered;
      e["dropped_queue"] = c.dropped_queue;
      e["gaps"] = c.gaps;
      e["late"] = c.late;
      e["duplicate"] = c.duplicate;
      e["corrupt"] = c.corrupt;
      e["missing"] = c.missing;
      e["absent_lost"] = c.absent_lost;
      e["losses"] = c.losses;
      e["reconnects"] = c.reconnects;
    }
    sensors.push_back(e);
  }
  j["sensors"] = sensors;
  nlohmann::json events = nlohmann::json::array();
  for (const capture::SensorEvent& e : s.events) {
    const bool named = e.sensor >= 0 && e.sensor < static_cast<int>(t.sensors.size());
    events.push_back({{"sensor", named ? t.sensors[e.sensor] : std::to_string(e.sensor)},
                      {"kind", capture::EventKindName(e.kind)},
                      {"time_s", 1e-6 * static_cast<double>(e.time_us)},
                      {"detail", e.detail}});
  }
  j["events"] = events;
  j["warnings"] = t.warnings;
  return j.dump(2);
}

}  // namespace voxmocap::live
