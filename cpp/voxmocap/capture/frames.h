// What the sensor layer hands on: depth frames as sensors deliver them, frame sets grouped
// by time, and what happened to the sensors on the way (counters and events).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace voxmocap::capture {

struct CapturedFrame {
  int sensor = 0;                   // index in the rig
  int64_t device_timestamp_us = 0;  // as the device stamped it
  int64_t timestamp_us = 0;         // device_timestamp_us + the sensor's time_offset_us: the rig's clock
  int frame_index = 0;              // the device's own count (OpenNI2 starts at 1)
  int64_t arrival_us = 0;           // when its reader handed it on (Source::NowUs)
  int width = 0, height = 0;
  std::vector<uint16_t> depth_mm;   // row-major, millimetres, 0 = no reading
};

struct FrameSet {
  int64_t index = 0;          // 0, 1, 2, ... in delivery order
  int64_t timestamp_us = 0;   // the earliest member's timestamp (rig clock)
  int64_t spread_us = 0;      // latest minus earliest member timestamp
  std::vector<bool> present;  // per rig sensor
  std::vector<CapturedFrame> frames;  // per rig sensor; empty where absent

  int num_present() const;
  bool complete() const { return num_present() == static_cast<int>(present.size()); }
};

// Per sensor: what came in and what the layer did with it. Every frame a reader read ends
// in exactly one of delivered, dropped_queue, late, duplicate or corrupt (or is still queued).
struct SensorCounters {
  int64_t received = 0;       // frames read from the device, file or folder
  int64_t gaps = 0;           // frames the device numbered but the reader never got (OpenNI2
                              // holds one frame a stream: a reader that falls behind loses it)
  int64_t delivered = 0;      // in a frame set
  int64_t dropped_queue = 0;  // the bounded queue was full: oldest frame dropped
  int64_t late = 0;           // arrived after its frame set had gone: dropped
  int64_t early = 0;          // held back, since it belongs to a later set than the one formed
  int64_t duplicate = 0;      // timestamp not after the sensor's previous frame: dropped
  int64_t corrupt = 0;        // wrong size, format or payload: skipped
  int64_t missing = 0;        // frame sets formed without this sensor while it was live
  int64_t absent_lost = 0;    // frame sets formed while this sensor was lost
  int64_t losses = 0;         // times marked lost
  int64_t reconnects = 0;     // times reopened after a loss
};

struct SensorEvent {
  enum class Kind { kLost, kRecovered, kReconnected, kFinished, kError };
  int sensor = 0;
  Kind kind = Kind::kLost;
  int64_t time_us = 0;               // wall time since the source opened
  int64_t last_timestamp_us = -1;    // of the sensor's last frame read before the event (rig clock)
  std::string detail;
};

const char* EventKindName(SensorEvent::Kind kind);

}  // namespace voxmocap::capture
