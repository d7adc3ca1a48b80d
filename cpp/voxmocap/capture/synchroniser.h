// Grouping the sensors' frames into frame sets by time. Single-threaded and clock-free
// (the caller passes the time), so every policy is deterministic and testable:
//
// - A set is formed around the earliest queued frame, t0: each sensor's oldest queued frame
//   within t0 + tolerance_us joins it (timestamps on the rig clock).
// - A sensor whose oldest frame lies beyond that window is known to have no frame for this
//   set: the frame is kept for a later set ("early") and the sensor counts as missing.
// - A live sensor with nothing queued is waited for, at most max_wait_us after the set's
//   first frame arrived; then the set goes without it ("missing").
//   A patient sensor (one paced by its reader: a file, a folder, a device in manual
//   pacing, whose next frame surely comes) is waited for until it is lost or finished.
// - A lost or finished sensor is not waited for; sets go on without it, flagged.
// - A frame whose timestamp is not after its sensor's previous one is a duplicate, and a
//   frame within the window of a set already delivered (or before it) is late: both dropped.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "voxmocap/capture/frames.h"

namespace voxmocap::capture {

struct SyncConfig {
  // Frames within this of a set's earliest one belong to it; 0 means half a frame period.
  int64_t tolerance_us = 0;
  // How long a set waits for a live sensor with nothing queued; 0 means two frame periods.
  int64_t max_wait_us = 0;
  // The frame period the defaults derive from.
  double frame_rate_hz = 30.0;

  void Validate() const;
  int64_t Tolerance() const;
  int64_t MaxWait() const;
};

enum class SensorState { kLive, kLost, kFinished };

class Synchroniser {
 public:
  Synchroniser(int num_sensors, const SyncConfig& config);

  // A frame read by sensor `frame.sensor`'s reader, arrived at `arrival_us` (caller's clock).
  void Push(CapturedFrame frame, int64_t arrival_us);
  void SetState(int sensor, SensorState state);
  void SetPatient(int sensor, bool patient);
  SensorState state(int sensor) const { return sensors_[sensor].state; }

  // The next frame set, if one can be formed at `now_us`; nullopt means wait.
  std::optional<FrameSet> Pop(int64_t now_us);
  // When Pop may next succeed without a new frame (the pending set's wait deadline), or -1.
  int64_t Deadline() const;
  // Nothing queued and every sensor finished.
  bool Exhausted() const;

  int queued(int sensor) const { return static_cast<int>(sensors_[sensor].queue.size()); }
  // Drops sensor `sensor`'s oldest queued frame (the bounded queue's policy); false if none.
  bool DropOldest(int sensor);
  const std::vector<SensorCounters>& counters() const { return counters_; }
  std::vector<SensorCounters>& mutable_counters() { return counters_; }
  int num_sensors() const { return static_cast<int>(sensors_.size()); }
  const SyncConfig& config() const { return config_; }

 private:
  struct Queued {
    CapturedFrame frame;
    int64_t arrival_us = 0;
  };
  struct PerSensor {
    std::deque<Queued> queue;
    SensorState state = SensorState::kLive;
    bool patient = false;
    bool has_last = false;
    int64_t last_timestamp_us = 0;  // of the last frame accepted into the queue
  };

  SyncConfig config_;
  int64_t tolerance_us_;
  int64_t max_wait_us_;
  std::vector<PerSensor> sensors_;
  std::vector<SensorCounters> counters_;
  bool has_emitted_ = false;
  int64_t last_set_timestamp_us_ = 0;
  int64_t next_index_ = 0;
};

}  // namespace voxmocap::capture
