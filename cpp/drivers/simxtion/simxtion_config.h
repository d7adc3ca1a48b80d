// The configuration of the simulated Xtion driver: which dataset folder its devices play,
// how fast, and which faults they show. It is a small JSON file named by the environment
// variable VOXMOCAP_SIMXTION_CONFIG; without the variable the driver presents no device.
//
//   {
//     "dataset": "path/to/dataset",        relative paths are relative to the config file
//     "sequence": "walk",                  default: the dataset's first sequence
//     "pacing": "realtime",                "realtime" (at the timestamps' pace, times 1/speed),
//                                          "fastest" (no waiting), or "manual" (one frame each
//                                          time a reader polls for one: OpenNI2's manual trigger)
//     "speed": 1.0,                        realtime only
//     "loop": false,                       start again after the last frame
//     "sensors": ["xtion1", "xtion2"],     default: every sensor of the dataset
//     "faults": {
//       "xtion2": {
//         "disconnect_after_frames": 10,   unplugged after delivering frame index 9
//         "reconnect_after_ms": 500,       plugged in again that long after (default: never)
//         "stall_at_frame": 5,             frame 5 comes stall_ms late (realtime: the frames
//         "stall_ms": 800,                 due meanwhile are never sent)
//         "corrupt_frames": [7],           sent torn: half the payload, garbage pixels
//         "timestamp_jitter_us": 2000,     uniform noise on every timestamp (seeded)
//         "repeat_timestamp_frames": [3],  frame k carries frame k-1's timestamp
//         "seed": 1
//       }
//     }
//   }
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace voxmocap::simxtion {

constexpr char kConfigEnvironmentVariable[] = "VOXMOCAP_SIMXTION_CONFIG";
constexpr char kUriPrefix[] = "simxtion://";

enum class Pacing { kRealtime, kFastest, kManual };

struct SensorFaults {
  int disconnect_after_frames = -1;
  int reconnect_after_ms = -1;
  int stall_at_frame = -1;
  int stall_ms = 0;
  std::set<int> corrupt_frames;
  int64_t timestamp_jitter_us = 0;
  std::set<int> repeat_timestamp_frames;
  uint64_t seed = 0;
};

struct Config {
  std::string dataset;
  std::string sequence;
  Pacing pacing = Pacing::kRealtime;
  double speed = 1.0;
  bool loop = false;
  std::vector<std::string> sensors;
  std::map<std::string, SensorFaults> faults;

  // Throws std::invalid_argument naming the file and the field.
  static Config Load(const std::string& path);
};

}  // namespace voxmocap::simxtion
