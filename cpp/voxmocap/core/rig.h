// The sensor rig: every depth sensor's intrinsics and pose in the world frame (rig.json).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/intrinsics.h"

namespace voxmocap {

// Each sensor's images are held at once (up to 16384 x 16384): a rig is a handful of them.
constexpr int kMaxSensors = 64;

// rig.json beyond this is not a rig (64 sensors take about 50 kB).
constexpr size_t kMaxRigFileBytes = size_t{16} << 20;

// A sensor's clock offset beyond an hour is a broken file, not a clock.
constexpr int64_t kMaxTimeOffsetUs = int64_t{3600} * 1000 * 1000;

// Names that become file or folder names (a sensor's, a sequence's) must be one plain path
// component: not empty, not "." or "..", no '/' or backslash, no control characters, at most 255
// bytes. Throws std::invalid_argument naming `where` otherwise.
void CheckPathComponent(const std::string& name, const std::string& where);

struct Sensor {
  std::string name;
  Intrinsics intrinsics;
  // Maps camera coordinates (OpenCV frame, metres) to world coordinates (Z up, metres).
  Eigen::Matrix4d world_from_camera = Eigen::Matrix4d::Identity();
  // Added to this sensor's frame timestamps to put them on the rig's clock.
  int64_t time_offset_us = 0;
  // Which device feeds this sensor in live capture: its serial or OpenNI2 URI; empty means
  // the next device in enumeration order.
  std::string device;

  Eigen::Matrix4d CameraFromWorld() const;
  Eigen::Vector3d CameraCentreWorld() const { return world_from_camera.block<3, 1>(0, 3); }
  // Whether a world point lies in front of the sensor and on a pixel of its image (whatever
  // the depth there: in view, not necessarily seen).
  bool HasInView(const Eigen::Vector3d& world_m) const;
};

struct Rig {
  std::vector<Sensor> sensors;

  // Throws std::invalid_argument naming the field: no sensors, duplicate names or names that
  // are not plain path components, a time offset beyond kMaxTimeOffsetUs, invalid intrinsics,
  // a world_from_camera that is not a rigid transform.
  void Validate() const;

  // How many sensors have the world point in view (Sensor::HasInView).
  int SensorsWithInView(const Eigen::Vector3d& world_m) const;

  // Index of the sensor called `name`; throws std::invalid_argument when there is none.
  int IndexOf(const std::string& name) const;

  std::string ToJson() const;
  static Rig FromJson(const std::string& text);
  static Rig Load(const std::string& path);
  void Save(const std::string& path) const;
};

// Throws std::invalid_argument (prefixed by `where`) unless `m` is a rigid transform:
// finite, orthonormal rotation with determinant +1, last row (0, 0, 0, 1).
void CheckRigidTransform(const Eigen::Matrix4d& m, const std::string& where);

}  // namespace voxmocap
