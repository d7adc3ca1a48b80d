// The sensor rig: every depth sensor's intrinsics and pose in the world frame (rig.json).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/intrinsics.h"

namespace voxmocap {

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
};

struct Rig {
  std::vector<Sensor> sensors;

  // Throws std::invalid_argument naming the field: no sensors, duplicate or empty names,
  // invalid intrinsics, a world_from_camera that is not a rigid transform.
  void Validate() const;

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
