// The live capture loop: frame sets from a source in, one skeleton line a frame set out,
// to a JSON Lines file and/or a UDP peer, with a status once a second.
//
//   source thread    Source::Next() -> [frame-set queue] (full: the oldest whole set is
//                    skipped and counted, so the pipeline always gets the newest complete
//                    moment and latency stays bounded; as-fast-as-possible waits instead)
//   pipeline threads SkeletonPipeline::Process over the sensors present -> [line queue], in
//                    the order of the frame sets (one thread, or several side by side)
//   writer thread    each line to the file and the UDP peer; the latency of a line is
//                    measured from the arrival of its set's last frame to its write
//   caller's thread  Run(): the status once a second, the stop conditions
//
// A sensor lost mid-capture leaves frame sets without it; they are processed with the
// sensors present and their lines name the missing ones. A played source ends when every
// sensor has finished, or when only lost ones are left beside finished ones. A failing output is reported and
// the others go on; when none is left, capture stops cleanly. A stop request (Ctrl-C,
// SIGTERM) forms no more frame sets and ends the loop once those formed are processed (the
// one waiting, if any, and those in hand): none is skipped by the stop, and files are closed
// whole.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "voxmocap/capture/source.h"
#include "voxmocap/forest/predict.h"
#include "voxmocap/live/heading_search.h"
#include "voxmocap/pipeline/skeleton_pipeline.h"

namespace voxmocap::live {

// A processed frame set as the pipeline thread hands it to a viewer: its depths (views into
// the frame set, valid during the call; null data where a sensor is missing), which sensors
// were present, and the pipeline's result (each person's turned voxels and posteriors when
// the session keeps them).
struct LiveFrameSet {
  int64_t frame = 0;
  int64_t timestamp_us = 0;
  const std::vector<DepthView>* depths = nullptr;
  const std::vector<bool>* present = nullptr;
  const PipelineResult* result = nullptr;
};

struct LiveCaptureOptions {
  // Frame sets kept waiting for the pipeline; a newer set then pushes out the oldest. One:
  // a pipeline slower than the sensors always takes the newest set (a second place only
  // made every set wait a frame period longer; docs/decisions.md), and one set can still
  // wait while the pipeline runs.
  int frame_set_queue = 1;
  // Lines kept waiting for the outputs (a slow disk); beyond, a line is dropped and counted.
  int line_queue = 256;
  // Pipeline threads, each running whole frame sets with every core (the pipeline's
  // num_threads, when set, for all its parallel regions): a frame set alone has the cores to
  // itself, and when the pipeline falls behind, the next set starts beside it and takes the
  // cores that the first one's serial parts (the heading's turns, each person's mean shift)
  // leave idle. Lines still leave in the order of their frame sets.
  int pipeline_workers = 2;
  // true: every frame set is processed, the source waiting for the pipeline (recordings
  // and folders read as fast as the pipeline goes); false: frame sets the pipeline has no
  // time for are skipped.
  bool process_every_frame_set = false;
  // Release frame sets at the pace of their timestamps (a dataset folder played as if live).
  bool pace_by_timestamps = false;
  // Each pipeline thread first runs the pipeline twice on a stand-in person in the empty
  // scene (pipeline/warm_up.h), and the source is read only then: the first frame sets are
  // processed at full speed instead of being skipped while the caches fill.
  bool warm_up = true;
  // The followed heading search while the pipeline falls behind (live/heading_search.h).
  HeadingSearch heading_search = HeadingSearch::kAdaptive;
  double seconds = 0;        // stop after this long of capture (0: at the source's end)
  int64_t max_frame_sets = 0;  // stop after this many frame sets formed (0: no limit)
  int status_interval_ms = 1000;
  std::string out_path;      // JSON Lines file, "-" for standard output, empty for none
  std::string udp;           // host:port, empty for none
  // Called on the writer thread with each line after the file and UDP have it (a viewer);
  // counts as an output. Must not throw.
  std::function<void(const std::string& line)> on_line;
  // Called on the pipeline thread with each frame set it processed, before its line is
  // queued (a viewer of depths and voxels: the pipeline waits for it). Must not throw.
  std::function<void(const LiveFrameSet& frame_set)> on_frame_set;

  void Validate() const;     // std::invalid_argument naming the field
};

// Percentiles from a fixed histogram: the memory stays the same over hours of capture.
class LatencyHistogram {
 public:
  void Add(double ms);
  void Clear();
  int64_t count() const { return count_; }
  double Percentile(double q) const;  // NaN when empty
  double max_ms() const { return max_ms_; }

 private:
  static constexpr int kBins = 20000;       // 0.1 ms each, up to 2 s
  static constexpr double kBinMs = 0.1;
  std::array<int64_t, kBins + 1> bins_{};   // the last bin holds everything beyond
  int64_t count_ = 0;
  double max_ms_ = 0;
};

struct StageMs {
  double segment = 0, carve = 0, turn = 0, classify = 0, joints = 0, total = 0;
};

// What the status line shows: over the last interval (rates, stage times, latency) and
// since the start (counts).
struct LiveStatus {
  double elapsed_s = 0;
  double interval_s = 0;
  std::vector<std::string> sensors;
  std::vector<double> input_fps;         // per sensor, frames received
  double output_fps = 0;                 // lines written
  StageMs stage_ms;                      // mean per processed frame set over the interval
  double latency_median_ms = 0, latency_p99_ms = 0;  // over the interval (NaN without lines)
  int64_t frame_sets = 0;                // formed by the source
  int64_t processed = 0;                 // through the pipeline
  int64_t skipped = 0;                   // pushed out of the queue: the pipeline was busy
  int64_t light_heading = 0;             // processed with the followed heading's earlier axis alone
  int64_t incomplete = 0;                // processed without every sensor
  int64_t lines_written = 0;
  int64_t lines_dropped = 0;             // the outputs fell behind
  int64_t pipeline_errors = 0;
  int64_t dropped_frames = 0;            // the source's queues, gaps and corrupt frames
  int64_t late_frames = 0;               // late and duplicate frames
  std::vector<std::string> lost_sensors;
  std::vector<std::string> warnings;     // new since the last status (an output failing, ...)
};

struct LiveSummary {
  LiveStatus totals;             // rates and times over the whole run
  double latency_max_ms = 0;
  std::vector<capture::SensorCounters> counters;
  std::vector<capture::SensorEvent> events;
  std::string stop_reason;       // "source ended", "time limit", "stop requested", "outputs failed"
  bool outputs_ok = true;        // every output wrote every line it was given
};

std::string FormatStatusLine(const LiveStatus& s);
// Several lines: the run's counts, rates, stage times, latency, per-sensor counters, events.
std::string FormatSummary(const LiveSummary& s);

class LiveCapture {
 public:
  // `pipeline` must have the source's sensors by name (its rig may be a newer calibration
  // of the same sensors). Opens the outputs (std::runtime_error naming one that cannot be
  // opened); throws std::invalid_argument for options that are not valid.
  LiveCapture(capture::Source& source, std::shared_ptr<const SkeletonPipeline> pipeline, LiveCaptureOptions options);
  ~LiveCapture();
  LiveCapture(const LiveCapture&) = delete;
  LiveCapture& operator=(const LiveCapture&) = delete;

  // Captures until the source ends, the time or frame limit, every output failing, or
  // `stop` returning true (polled every few ms from this thread). `on_status` is called
  // from this thread once an interval. Closes the outputs before returning.
  LiveSummary Run(const std::function<bool()>& stop, const std::function<void(const LiveStatus&)>& on_status);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace voxmocap::live
