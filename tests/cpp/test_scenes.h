// Test helpers: rigs of sensors around the origin and rendered analytic scenes.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "voxmocap/carve/carver.h"
#include "voxmocap/core/rig.h"
#include "voxmocap/render/analytic_scene.h"

namespace voxmocap::testing {

// world_from_camera of a camera at `eye` looking at `target`, image up towards +Z.
inline Eigen::Matrix4d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = (target - eye).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 1>(0, 0) = right;
  m.block<3, 1>(0, 1) = down;
  m.block<3, 1>(0, 2) = forward;
  m.block<3, 1>(0, 3) = eye;
  return m;
}

// `n` Xtion-class sensors on a ring of `radius` at `height`, looking at `target`.
inline Rig RingRig(int n, double radius = 2.5, double height = 1.3,
                   const Eigen::Vector3d& target = {0, 0, 0.9}, double first_angle = 0.3) {
  Rig rig;
  for (int i = 0; i < n; ++i) {
    const double a = first_angle + 2 * M_PI * i / n;
    Sensor s;
    s.name = "cam" + std::to_string(i);
    s.world_from_camera = LookAt({radius * std::cos(a), radius * std::sin(a), height}, target);
    rig.sensors.push_back(s);
  }
  return rig;
}

// Object ids at or above this are scenery (room, furniture): label 0 in the label images.
constexpr uint8_t kSceneryId = 100;

// Rendered depth and labels of every sensor: a pixel's label is the id of the object it
// sees, or 0 for scenery.
struct RenderedFrameSet {
  std::vector<std::vector<uint16_t>> depth;
  std::vector<std::vector<uint8_t>> labels;
  std::vector<SensorImages> Images(const Rig& rig) const {
    std::vector<SensorImages> out;
    for (size_t s = 0; s < depth.size(); ++s) {
      const auto& k = rig.sensors[s].intrinsics;
      out.push_back({{depth[s].data(), k.width, k.height}, {labels[s].data(), k.width, k.height}});
    }
    return out;
  }
};

inline RenderedFrameSet RenderScene(const Rig& rig, const AnalyticScene& scene) {
  RenderedFrameSet f;
  for (const Sensor& s : rig.sensors) {
    std::vector<uint16_t> d;
    std::vector<uint8_t> ids;
    scene.Render(s, 8.0, &d, &ids);
    f.depth.push_back(d);
    for (auto& id : ids) id = id >= kSceneryId ? 0 : id;
    f.labels.push_back(ids);
  }
  return f;
}

// A floor and four walls (scenery), so that every pixel around the objects reads.
inline std::vector<Solid> Room() {
  return {Solid::Plane({0, 0, 0}, {0, 0, 1}, kSceneryId), Solid::Plane({4, 0, 0}, {1, 0, 0}, kSceneryId + 1),
          Solid::Plane({-4, 0, 0}, {-1, 0, 0}, kSceneryId + 2), Solid::Plane({0, 4, 0}, {0, 1, 0}, kSceneryId + 3),
          Solid::Plane({0, -4, 0}, {0, -1, 0}, kSceneryId + 4)};
}

// A person-sized stand-in of boxes, limbs and a head at (x, y), all labelled `id`.
inline std::vector<Solid> BoxPerson(double x, double y, uint8_t id) {
  return {Solid::Box({x - 0.09, y, 0.42}, {0.07, 0.09, 0.42}, Eigen::Matrix3d::Identity(), id),
          Solid::Box({x + 0.09, y, 0.42}, {0.07, 0.09, 0.42}, Eigen::Matrix3d::Identity(), id),
          Solid::Box({x, y, 1.15}, {0.2, 0.11, 0.3}, Eigen::Matrix3d::Identity(), id),
          Solid::Cylinder({x - 0.22, y, 1.4}, {x - 0.5, y - 0.1, 1.1}, 0.05, id),
          Solid::Cylinder({x + 0.22, y, 1.4}, {x + 0.45, y + 0.1, 1.0}, 0.05, id),
          Solid::Sphere({x, y, 1.6}, 0.11, id)};
}

}  // namespace voxmocap::testing
