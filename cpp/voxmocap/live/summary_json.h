// A capture's summary as a JSON object, for programs: what `voxmocap-capture
// --summary-json` writes and the Python binding returns (as a dict).
//
//   {"stop_reason", "elapsed_s", "frame_sets", "processed", "skipped", "incomplete",
//    "pipeline_errors", "lines_written", "lines_dropped", "outputs_ok", "output_fps",
//    "stage_ms": {"segment", "carve", "turn", "classify", "joints", "total"},
//    "latency_ms": {"median", "p99", "max"},
//    "sensors": [{"name", "input_fps", "received", "delivered", "dropped_queue", "gaps", "late",
//                 "duplicate", "corrupt", "missing", "absent_lost", "losses", "reconnects"}],
//    "events": [{"sensor", "kind", "time_s", "detail"}], "warnings": [...]}
#pragma once

#include <string>

#include "voxmocap/live/live_capture.h"

namespace voxmocap::live {

std::string SummaryToJson(const LiveSummary& summary);

}  // namespace voxmocap::live
