#include "voxmocap/capture/synchroniser.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "voxmocap/core/check.h"

namespace voxmocap::capture {

int FrameSet::num_present() const { return static_cast<int>(std::count(present.begin(), present.end(), true)); }

const char* EventKindName(SensorEvent::Kind kind) {
  switch (kind) {
    case SensorEvent::Kind::kLost:
      return "lost";
    case SensorEvent::Kind::kRecovered:
      return "recovered";
    case SensorEvent::Kind::kReconnected:
      return "reconnected";
    case SensorEvent::Kind::kFinished:
      return "finished";
    case SensorEvent::Kind::kError:
      return "error";
  }
  return "unknown";
}

void SyncConfig::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(frame_rate_hz) && frame_rate_hz > 0,
                 "SyncConfig.frame_rate_hz: must be > 0, got " << frame_rate_hz);
  VOXMOCAP_CHECK(tolerance_us >= 0, "SyncConfig.tolerance_us: must be >= 0 (0 = half a frame period)");
  VOXMOCAP_CHECK(max_wait_us >= 0, "SyncConfig.max_wait_us: must be >= 0 (0 = two frame periods)");
}

int64_t SyncConfig::Tolerance() const {
  return tolerance_us > 0 ? tolerance_us : static_cast<int64_t>(std::llround(0.5e6 / frame_rate_hz));
}

int64_t SyncConfig::MaxWait() const {
  return max_wait_us > 0 ? max_wait_us : static_cast<int64_t>(std::llround(2e6 / frame_rate_hz));
}

Synchroniser::Synchroniser(int num_sensors, const SyncConfig& config) : config_(config) {
  VOXMOCAP_CHECK(num_sensors > 0, "Synchroniser: needs at least one sensor");
  config.Validate();
  tolerance_us_ = config.Tolerance();
  max_wait_us_ = config.MaxWait();
  sensors_.resize(num_sensors);
  counters_.resize(num_sensors);
}

void Synchroniser::Push(CapturedFrame frame, int64_t arrival_us) {
  const int s = frame.sensor;
  VOXMOCAP_CHECK(s >= 0 && s < num_sensors(), "Synchroniser: sensor " << s << " out of range");
  frame.arrival_us = arrival_us;
  PerSensor& p = sensors_[s];
  SensorCounters& c = counters_[s];
  ++c.received;
  if (p.has_last && frame.timestamp_us <= p.last_timestamp_us) {
    ++c.duplicate;
    return;
  }
  p.has_last = true;
  p.last_timestamp_us = frame.timestamp_us;
  if (has_emitted_ && frame.timestamp_us <= last_set_timestamp_us_ + tolerance_us_) {
    ++c.late;
    return;
  }
  p.queue.push_back({std::move(frame), arrival_us});
}

void Synchroniser::SetState(int sensor, SensorState state) {
  VOXMOCAP_CHECK(sensor >= 0 && sensor < num_sensors(), "Synchroniser: sensor " << sensor << " out of range");
  sensors_[sensor].state = state;
}

void Synchroniser::SetPatient(int sensor, bool patient) {
  VOXMOCAP_CHECK(sensor >= 0 && sensor < num_sensors(), "Synchroniser: sensor " << sensor << " out of range");
  sensors_[sensor].patient = patient;
}

bool Synchroniser::DropOldest(int sensor) {
  auto& q = sensors_[sensor].queue;
  if (q.empty()) return false;
  q.pop_front();
  ++counters_[sensor].dropped_queue;
  return true;
}

namespace {
constexpr int64_t kNone = std::numeric_limits<int64_t>::max();
}

int64_t Synchroniser::Deadline() const {
  int64_t t0 = kNone;
  for (const auto& p : sensors_) {
    if (!p.queue.empty()) t0 = std::min(t0, p.queue.front().frame.timestamp_us);
  }
  if (t0 == kNone) return -1;
  int64_t first_arrival = kNone;
  bool waiting = false, patient = false;
  for (const auto& p : sensors_) {
    if (!p.queue.empty() && p.queue.front().frame.timestamp_us <= t0 + tolerance_us_) {
      first_arrival = std::min(first_arrival, p.queue.front().arrival_us);
    } else if (p.queue.empty() && p.state == SensorState::kLive) {
      (p.patient ? patient : waiting) = true;
    }
  }
  return waiting && !patient ? first_arrival + max_wait_us_ : -1;
}

std::optional<FrameSet> Synchroniser::Pop(int64_t now_us) {
  int64_t t0 = kNone;
  for (const auto& p : sensors_) {
    if (!p.queue.empty()) t0 = std::min(t0, p.queue.front().frame.timestamp_us);
  }
  if (t0 == kNone) return std::nullopt;
  const int n = num_sensors();
  std::vector<bool> member(n, false);
  int64_t first_arrival = kNone;
  bool waiting = false, patient = false;
  for (int s = 0; s < n; ++s) {
    const PerSensor& p = sensors_[s];
    if (!p.queue.empty() && p.queue.front().frame.timestamp_us <= t0 + tolerance_us_) {
      member[s] = true;
      first_arrival = std::min(first_arrival, p.queue.front().arrival_us);
    } else if (p.queue.empty() && p.state == SensorState::kLive) {
      (p.patient ? patient : waiting) = true;
    }
  }
  if (patient) return std::nullopt;
  if (waiting && now_us < first_arrival + max_wait_us_) return std::nullopt;

  FrameSet set;
  set.index = next_index_++;
  set.timestamp_us = t0;
  set.present = member;
  set.frames.resize(n);
  int64_t latest = t0;
  for (int s = 0; s < n; ++s) {
    PerSensor& p = sensors_[s];
    SensorCounters& c = counters_[s];
    if (member[s]) {
      set.frames[s] = std::move(p.queue.front().frame);
      p.queue.pop_front();
      latest = std::max(latest, set.frames[s].timestamp_us);
      ++c.delivered;
    } else if (p.state == SensorState::kLive) {
      ++c.missing;
      if (!p.queue.empty()) ++c.early;
    } else {
      ++c.absent_lost;
      if (!p.queue.empty()) ++c.early;
    }
  }
  set.spread_us = latest - t0;
  has_emitted_ = true;
  last_set_timestamp_us_ = t0;
  // Frames still queued within the window just delivered can no longer join a set.
  for (int s = 0; s < n; ++s) {
    auto& q = sensors_[s].queue;
    while (!q.empty() && q.front().frame.timestamp_us <= t0 + tolerance_us_) {
      q.pop_front();
      ++counters_[s].late;
    }
  }
  return set;
}

bool Synchroniser::Exhausted() const {
  for (const auto& p : sensors_) {
    if (!p.queue.empty() || p.state != SensorState::kFinished) return false;
  }
  return true;
}

}  // namespace voxmocap::capture
