// Test material for the sensor layer: a small dataset folder written here (seeded noise
// depth, per-sensor timestamps) and the simulated Xtion driver's configuration naming it.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "test_dirs.h"
#include "voxmocap/core/rig.h"
#include "voxmocap/io/png_io.h"

namespace voxmocap::capture::testing {

struct SimDataset {
  std::string path;
  Rig rig;
  int num_frames = 0;
  std::vector<std::vector<std::vector<uint16_t>>> depth;  // [sensor][frame] pixels
  std::vector<std::vector<int64_t>> timestamps_us;       // [sensor][frame]
};

using voxmocap::testing::FreshDir;

// Sensors xtion1..N at 640x480; frame f of sensor s is stamped f * 33333 + 1000 * s + 5000 us
// (a few milliseconds between sensors, as unsynchronised devices have).
inline SimDataset WriteSimDataset(const std::string& name, int num_sensors, int num_frames, uint32_t seed = 7) {
  SimDataset d;
  d.path = FreshDir(name);
  d.num_frames = num_frames;
  for (int s = 0; s < num_sensors; ++s) {
    Sensor sensor;
    sensor.name = "xtion" + std::to_string(s + 1);
    sensor.intrinsics = Intrinsics::XtionDefault();
    sensor.world_from_camera(0, 3) = s;
    d.rig.sensors.push_back(sensor);
  }
  d.rig.Save(d.path + "/rig.json");
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> depth_mm(0, 9000);
  const int w = 640, h = 480;
  ::mkdir((d.path + "/seq").c_str(), 0755);
  ::mkdir((d.path + "/seq/depth").c_str(), 0755);
  std::ofstream csv(d.path + "/seq/timestamps.csv");
  csv << "frame,sensor,timestamp_us\n";
  d.depth.resize(num_sensors);
  d.timestamps_us.resize(num_sensors);
  for (int s = 0; s < num_sensors; ++s) {
    const std::string folder = d.path + "/seq/depth/" + d.rig.sensors[s].name;
    ::mkdir(folder.c_str(), 0755);
    for (int f = 0; f < num_frames; ++f) {
      std::vector<uint16_t> pixels(w * h);
      // A slope with sparse noise: compressible like depth, yet every pixel checked.
      const int base = depth_mm(rng);
      for (int i = 0; i < w * h; ++i) pixels[i] = static_cast<uint16_t>((i % 61 == 0) ? depth_mm(rng) : base + (i / w) % 50 + (i % w) / 16);
      char file[32];
      std::snprintf(file, sizeof(file), "/%06d.png", f);
      WritePng16(folder + file, pixels.data(), w, h);
      d.depth[s].push_back(std::move(pixels));
      const int64_t t = static_cast<int64_t>(f) * 33333 + 1000 * s + 5000;
      d.timestamps_us[s].push_back(t);
      csv << f << "," << d.rig.sensors[s].name << "," << t << "\n";
    }
  }
  csv.close();
  std::ofstream meta(d.path + "/dataset.json");
  meta << "{\"format\": \"voxmocap-dataset\", \"format_version\": 1, \"sensors\": [";
  for (int s = 0; s < num_sensors; ++s) meta << (s ? ", " : "") << "\"" << d.rig.sensors[s].name << "\"";
  meta << "], \"frame_rate_hz\": 30.0, \"sequences\": [{\"name\": \"seq\", \"num_frames\": " << num_frames << "}]}\n";
  return d;
}

// Writes the driver's configuration beside the dataset and points the driver at it; the
// driver reads it when OpenNI2 initialises (the next source opened).
inline std::string ConfigureSimDriver(const SimDataset& d, const std::string& pacing, const std::string& faults = "{}",
                                      const std::string& extra = "") {
  const std::string path = d.path + "/simxtion.json";
  std::ofstream out(path);
  out << "{\"dataset\": \"" << d.path << "\", \"sequence\": \"seq\", \"pacing\": \"" << pacing << "\", \"faults\": "
      << faults << extra << "}\n";
  out.close();
  ::setenv("VOXMOCAP_SIMXTION_CONFIG", path.c_str(), 1);
  return path;
}

}  // namespace voxmocap::capture::testing
