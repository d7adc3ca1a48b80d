// Exact depth images of scenes made of analytic solids (planes, spheres, boxes, capped
// cylinders), by ray casting. The test fixture of segmentation and carving, and the scene
// of the built-in demo: its depth is known in closed form, so carving can be checked
// against the geometry itself.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/rig.h"

namespace voxmocap {

struct Solid {
  enum class Kind { kPlane, kSphere, kBox, kCylinder };
  Kind kind = Kind::kSphere;
  // The id written to the object image; 0 is reserved for "nothing hit".
  uint8_t object_id = 1;
  // Plane: a point on it and its normal. Sphere: centre. Box: centre. Cylinder: axis start.
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  // Plane: normal. Cylinder: axis end. Unused otherwise.
  Eigen::Vector3d vector = Eigen::Vector3d::UnitZ();
  double radius = 0.1;                                       // sphere, cylinder
  Eigen::Vector3d half_extents = Eigen::Vector3d::Constant(0.1);  // box
  Eigen::Matrix3d world_from_box = Eigen::Matrix3d::Identity();   // box orientation

  static Solid Plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, uint8_t id);
  static Solid Sphere(const Eigen::Vector3d& centre, double radius, uint8_t id);
  static Solid Box(const Eigen::Vector3d& centre, const Eigen::Vector3d& half_extents,
                   const Eigen::Matrix3d& world_from_box, uint8_t id);
  static Solid Cylinder(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double radius,
                        uint8_t id);

  // Smallest ray parameter t > t_min at which origin + t * dir enters or leaves the solid;
  // +inf when the ray misses. `dir` need not be unit length.
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min) const;
  // Whether a world point lies inside the solid (a plane's inside is its back half-space).
  bool Contains(const Eigen::Vector3d& p) const;
  // Closed-form volume (infinite for a plane).
  double Volume() const;
};

struct AnalyticScene {
  std::vector<Solid> solids;

  // The nearest solid along a ray: its t (+inf when none) and its object id (0 when none).
  double FirstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, uint8_t* id) const;

  // Renders what `sensor` sees: depth in whole millimetres along the optical axis
  // (0 where nothing is hit or beyond max_range_m) and the id of the solid hit per pixel.
  // Images are row-major, width * height. Rows are shared between the cores.
  void Render(const Sensor& sensor, double max_range_m, std::vector<uint16_t>* depth_mm,
              std::vector<uint8_t>* object_ids) const;
};

}  // namespace voxmocap
