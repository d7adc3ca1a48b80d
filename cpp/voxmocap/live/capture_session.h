// Everything `voxmocap-capture` sets up before the loop, in the order that refuses bad
// input before a sensor is touched: the model (and the settings it carries), the rig, the
// source (devices, a recording folder or a dataset folder), a recording of the raw streams
// alongside, the empty scene, the pipeline. The executable and the Python binding both
// run capture through this, so the two cannot drift apart.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "voxmocap/capture/recording.h"
#include "voxmocap/capture/source.h"
#include "voxmocap/live/live_capture.h"
#include "voxmocap/pipeline/skeleton_pipeline.h"

namespace voxmocap::live {

struct CaptureSessionOptions {
  std::string model_path;
  // Required for devices; for a folder, the folder's own rig.json unless given (a newer
  // calibration of the same sensors).
  std::string rig_path;
  // "devices", a recording folder (recording.json) or a dataset folder (dataset.json).
  std::string source = "devices";
  std::string sequence;  // a dataset's sequence (default: its first)
  // The empty scene: "" (a dataset's own background frames, else 30 frame sets learnt at
  // the start), a number of frame sets learnt at the start (the room must be empty), or a
  // dataset or recording folder of the empty room.
  std::string background;
  std::string record_folder;   // record the devices' raw streams into .oni files here
  bool realtime = true;        // false: as fast as possible, every frame set processed
  double voxel_size_m = 0;     // the grid to carve; 0: the model's (anything else must equal it)
  int threads = 0;             // the forest's; 0: every core
  // Keep each person's turned voxels and every part's posteriors in the results handed to
  // loop.on_frame_set (a viewer colouring voxels by part); the forest then scores every part.
  bool keep_voxels = false;
  capture::SourceOptions source_options;  // its playback speed and blocking are set here
  LiveCaptureOptions loop;     // its pacing fields are set from `realtime` and the source
};

constexpr int kDefaultBackgroundFrameSets = 30;

class CaptureSession {
 public:
  // Throws std::invalid_argument or std::runtime_error with a message for the user
  // (naming the file, the field or the sensor) for anything that prevents capture.
  // `log` receives what a user should see while setting up (the device mapping, where the
  // empty scene comes from).
  CaptureSession(CaptureSessionOptions options, const std::function<void(const std::string&)>& log,
                 const std::function<bool()>& stop);
  ~CaptureSession();
  CaptureSession(const CaptureSession&) = delete;
  CaptureSession& operator=(const CaptureSession&) = delete;

  LiveSummary Run(const std::function<bool()>& stop, const std::function<void(const LiveStatus&)>& on_status);

  capture::Source& source() { return *source_; }
  const SkeletonPipeline& pipeline() const { return *pipeline_; }
  // The recording, complete once Run returned (empty folder when not recording).
  const capture::RecordingInfo* recording() const { return recording_done_ ? &recording_info_ : nullptr; }

 private:
  CaptureSessionOptions options_;
  std::unique_ptr<capture::Source> source_;
  std::unique_ptr<capture::Recording> recording_;
  capture::RecordingInfo recording_info_;
  bool recording_done_ = false;
  std::shared_ptr<const SkeletonPipeline> pipeline_;
  std::unique_ptr<LiveCapture> loop_;
};

}  // namespace voxmocap::live
