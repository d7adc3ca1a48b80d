// The dataset folder read from C++ (python/voxmocap/dataset.py defines and writes it):
// what the simulated sensor driver and the dataset source need to play its depth frames.
// Only the layout is read here; every check of image content happens when a frame is read.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "voxmocap/core/rig.h"

namespace voxmocap {

struct DatasetSequenceEntry {
  std::string name;
  int num_frames = 0;
};

struct DatasetFolder {
  std::string path;
  Rig rig;
  std::vector<std::string> sensors;  // dataset.json's order, equal to the rig's
  double frame_rate_hz = 30.0;
  std::vector<DatasetSequenceEntry> sequences;
  int background_frames = 0;  // frames of the empty scene under background/<sensor>/

  // Reads dataset.json and rig.json; throws std::invalid_argument naming the file and field
  // (missing dataset.json, another format or version, sensors that differ from the rig's).
  static DatasetFolder Open(const std::string& path);

  // The entry of sequence `name`; an empty name means the first sequence.
  const DatasetSequenceEntry& Sequence(const std::string& name) const;

  // Per sensor, per frame the frame time in microseconds, as the Python reader gives it:
  // timestamps.csv where it has the frame, else joints.csv's frame time, else
  // frame * round(1e6 / frame_rate_hz).
  std::vector<std::vector<int64_t>> SensorTimestampsUs(const std::string& sequence) const;

  std::string DepthPath(const std::string& sequence, int sensor, int frame) const;
  std::string BackgroundPath(int sensor, int frame) const;
};

}  // namespace voxmocap
