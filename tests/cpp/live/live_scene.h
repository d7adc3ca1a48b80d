// Test material for live capture: a dataset folder of a rendered room with a box person
// walking through it (background frames of the empty room, per-sensor timestamps), and a
// small model file of the body-part table, so that the whole loop runs on real frames.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "test_dirs.h"
#include "test_forests.h"
#include "test_scenes.h"
#include "voxmocap/forest/model_io.h"
#include "voxmocap/io/png_io.h"

namespace voxmocap::live::testing {

using voxmocap::testing::FreshDir;

struct LiveScene {
  std::string path;  // the dataset folder
  Rig rig;
  int num_frames = 0;
  std::vector<std::vector<std::vector<uint16_t>>> depth;  // [frame][sensor]
  std::vector<int64_t> frame_set_times_us;                // the earliest sensor's stamp a frame
};

// Sensors xtion1..3 on a ring; frame f of sensor s is stamped f * 33333 + 2000 * s us.
inline LiveScene WriteLiveScene(const std::string& name, int num_frames) {
  LiveScene d;
  d.path = FreshDir(name);
  d.num_frames = num_frames;
  d.rig = voxmocap::testing::RingRig(3);
  for (size_t s = 0; s < d.rig.sensors.size(); ++s) d.rig.sensors[s].name = "xtion" + std::to_string(s + 1);
  d.rig.Save(d.path + "/rig.json");
  const auto room = voxmocap::testing::Room();
  const auto empty = voxmocap::testing::RenderScene(d.rig, {room}).depth;
  ::mkdir((d.path + "/background").c_str(), 0755);
  ::mkdir((d.path + "/seq").c_str(), 0755);
  ::mkdir((d.path + "/seq/depth").c_str(), 0755);
  for (const Sensor& s : d.rig.sensors) {
    ::mkdir((d.path + "/background/" + s.name).c_str(), 0755);
    ::mkdir((d.path + "/seq/depth/" + s.name).c_str(), 0755);
  }
  const int w = d.rig.sensors[0].intrinsics.width, h = d.rig.sensors[0].intrinsics.height;
  for (size_t s = 0; s < d.rig.sensors.size(); ++s) {
    WritePng16(d.path + "/background/" + d.rig.sensors[s].name + "/000000.png", empty[s].data(), w, h);
  }
  std::ofstream csv(d.path + "/seq/timestamps.csv");
  csv << "frame,sensor,timestamp_us\n";
  for (int f = 0; f < num_frames; ++f) {
    std::vector<Solid> scene = room;
    const std::vector<Solid> person = voxmocap::testing::BoxPerson(-0.4 + 0.03 * f, 0.1, 1);
    scene.insert(scene.end(), person.begin(), person.end());
    d.depth.push_back(voxmocap::testing::RenderScene(d.rig, {scene}).depth);
    char file[32];
    std::snprintf(file, sizeof(file), "/%06d.png", f);
    for (size_t s = 0; s < d.rig.sensors.size(); ++s) {
      WritePng16(d.path + "/seq/depth/" + d.rig.sensors[s].name + file, d.depth[f][s].data(), w, h);
      csv << f << "," << d.rig.sensors[s].name << "," << static_cast<int64_t>(f) * 33333 + 2000 * s << "\n";
    }
    d.frame_set_times_us.push_back(static_cast<int64_t>(f) * 33333);
  }
  csv.close();
  std::ofstream meta(d.path + "/dataset.json");
  meta << "{\"format\": \"voxmocap-dataset\", \"format_version\": 1, \"sensors\": [\"xtion1\", \"xtion2\", \"xtion3\"],"
       << " \"frame_rate_hz\": 30.0, \"background_frames\": 1, \"sequences\": [{\"name\": \"seq\", \"num_frames\": "
       << num_frames << "}]}\n";
  return d;
}

inline std::string WriteModel(const std::string& folder, double voxel_size_m = 0.01) {
  const std::string path = folder + "/model.vxf";
  forest::SaveForest(voxmocap::testing::LeaningForest(voxel_size_m), path);
  return path;
}

inline std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// Points the simulated Xtion driver at the scene; read when OpenNI2 next initialises.
// speed: the realtime pacing's speed (1: the timestamps' pace).
inline void ConfigureSimDriver(const LiveScene& d, const std::string& pacing, const std::string& faults = "{}",
                               bool loop = false, double speed = 1.0) {
  const std::string path = d.path + "/simxtion.json";
  std::ofstream out(path);
  out << "{\"dataset\": \"" << d.path << "\", \"sequence\": \"seq\", \"pacing\": \"" << pacing
      << "\", \"loop\": " << (loop ? "true" : "false") << ", \"speed\": " << speed << ", \"faults\": " << faults
      << "}\n";
  out.close();
  ::setenv("VOXMOCAP_SIMXTION_CONFIG", path.c_str(), 1);
}

}  // namespace voxmocap::live::testing
