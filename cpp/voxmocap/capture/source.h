// One source of synchronised frame sets, whatever delivers the frames: OpenNI2 devices,
// a recording of .oni files, or a dataset folder. Each sensor has a reader on its own
// thread; it hands frames to a bounded queue (a slow consumer drops the oldest and counts
// them; sources paced by their reader may instead make the reader wait); the consumer's
// Next() groups them into frame sets (synchroniser.h). A sensor that stops delivering is
// marked lost and the others go on; nothing a sensor does ends the others' stream.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <pthread.h>

#include "voxmocap/capture/frames.h"
#include "voxmocap/capture/synchroniser.h"
#include "voxmocap/core/rig.h"

namespace voxmocap::capture {

struct SourceOptions {
  SyncConfig sync;
  int queue_capacity = 8;       // frames a sensor, waiting to be grouped
  // true: a full queue drops its oldest frame (live devices are never held up);
  // false: the reader waits for room (recordings and folders, read as fast as consumed).
  bool drop_oldest = true;
  int lost_timeout_ms = 1000;   // a live sensor that delivers nothing this long is lost
  bool reconnect = true;        // reopen a lost device in the background
  int reconnect_interval_ms = 250;
  // For devices with a playback speed (.oni files, simulated devices): -1 one frame per
  // read (as fast as the consumer reads), 0 as fast as possible, > 0 real time times this.
  // NaN leaves the device as it is.
  double playback_speed = -1.0;
  // true: the readers wait for Source::Start() (or the first Next()), so that a recorder
  // attached meanwhile gets the first frame (devices paced by their reads send none before);
  // OpenNI2 devices start their depth streams only then, so none of a live sensor's frames
  // go stale meanwhile (a stream that then fails to start finishes its sensor, reported).
  bool paused = false;

  void Validate() const;
};

// Which device or file feeds which rig sensor.
struct SensorBinding {
  std::string sensor;  // the rig's name
  std::string uri;     // device URI, .oni path or dataset folder
  std::string serial;
  std::string how;     // "serial", "uri", "enumeration order", "recording", "dataset"
  float horizontal_fov_rad = 0, vertical_fov_rad = 0;  // the device's own, 0 if unknown
};

class Source;

// One sensor's producer; Run() is its thread and returns once source.stopping().
class SensorReader {
 public:
  virtual ~SensorReader() = default;
  virtual void Run(Source& source) = 0;
  // Asks Run() to return soon (called before joining).
  virtual void Interrupt() {}
  virtual SensorBinding binding() const = 0;
  // Records what the sensor delivers into an .oni file at `path` (devices only).
  virtual bool StartRecording(const std::string& path, std::string* error) {
    (void)path;
    *error = "this source cannot record";
    return false;
  }
  // Closes the file; returns the device timestamp of its first frame (the file stores times
  // from 0), or -1 when it holds none.
  virtual int64_t StopRecording() { return -1; }
};

class Source {
 public:
  Source(Rig rig, std::vector<std::unique_ptr<SensorReader>> readers, const SourceOptions& options,
         std::string description);
  ~Source();
  Source(const Source&) = delete;
  Source& operator=(const Source&) = delete;

  // Starts the readers of a source opened paused; idempotent, and nothing once closed.
  void Start();
  bool started() const;
  // The next frame set (starting a paused source first), waiting at most timeout_ms (< 0: until one comes or the source
  // ends); nullopt on timeout or at the end (finished() tells which).
  std::optional<FrameSet> Next(int timeout_ms);
  // Every sensor finished and every frame handed on.
  bool finished() const;
  // Stops the readers, joins them and closes their devices and files; idempotent.
  void Close();

  const Rig& rig() const { return rig_; }
  const std::string& description() const { return description_; }
  std::vector<SensorBinding> bindings() const;
  // Throws std::out_of_range once closed.
  SensorReader& reader(int sensor) { return *readers_.at(sensor); }
  std::vector<SensorCounters> counters() const;
  std::vector<SensorEvent> events() const;
  std::vector<SensorState> states() const;
  // CPU time this layer spent so far: the readers' threads and the consumer inside Next().
  double cpu_seconds() const;

  // For readers.
  bool stopping() const { return stopping_.load(); }
  const SourceOptions& options() const { return options_; }
  int64_t NowUs() const;
  // Hands a frame on; returns false when the source is stopping.
  bool Deliver(CapturedFrame frame);
  void CountCorrupt(int sensor);
  void CountGaps(int sensor, int64_t frames);
  // Makes `sensor`'s reader wait for room instead of dropping (a device paced by its reads).
  void SetBlocking(int sensor, bool blocking);
  void MarkLost(int sensor, const std::string& why);
  void MarkLive(int sensor, SensorEvent::Kind kind, const std::string& why);
  void MarkFinished(int sensor, const std::string& why);
  void ReportError(int sensor, const std::string& what);
  // Sleeps up to ms, waking early when the source stops; false if stopping.
  bool Sleep(int ms);

 private:
  void AddEvent(int sensor, SensorEvent::Kind kind, const std::string& detail);

  Rig rig_;
  SourceOptions options_;
  std::string description_;
  std::vector<std::unique_ptr<SensorReader>> readers_;
  std::vector<SensorBinding> closed_bindings_;
  struct ReaderTask;
  std::vector<std::shared_ptr<ReaderTask>> tasks_;
  std::vector<clockid_t> thread_clocks_;
  std::vector<bool> clock_ready_;
  std::vector<int64_t> last_timestamp_us_;
  std::vector<bool> blocking_;  // guarded by mutex_

  mutable std::mutex mutex_;
  std::condition_variable frames_changed_;  // readers -> consumer
  std::condition_variable room_;            // consumer -> waiting readers
  Synchroniser sync_;
  std::vector<SensorEvent> events_;
  std::atomic<bool> stopping_{false};
  bool closed_ = false;
  bool started_ = false;
  int64_t start_ns_ = 0;
  double consumer_cpu_s_ = 0;
  std::vector<double> reader_cpu_s_;        // a finished reader's CPU time
  std::vector<double> reader_cpu_start_s_;  // its pool thread's CPU time when it started
};

}  // namespace voxmocap::capture
