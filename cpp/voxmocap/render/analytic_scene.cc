#include "voxmocap/render/analytic_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "voxmocap/core/check.h"

namespace voxmocap {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Roots of a t^2 + 2 b t + c = 0 greater than t_min, the smaller first.
double SmallestRootAbove(double a, double b, double c, double t_min) {
  const double disc = b * b - a * c;
  if (disc < 0 || a <= 0) return kInf;
  const double s = std::sqrt(disc);
  const double t0 = (-b - s) / a, t1 = (-b + s) / a;
  if (t0 > t_min) return t0;
  if (t1 > t_min) return t1;
  return kInf;
}
}  // namespace

Solid Solid::Plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, uint8_t id) {
  VOXMOCAP_CHECK(normal.norm() > 0, "Solid::Plane: normal must be non-zero");
  Solid s;
  s.kind = Kind::kPlane;
  s.point = point;
  s.vector = normal.normalized();
  s.object_id = id;
  return s;
}

Solid Solid::Sphere(const Eigen::Vector3d& centre, double radius, uint8_t id) {
  VOXMOCAP_CHECK(radius > 0, "Solid::Sphere: radius must be positive");
  Solid s;
  s.kind = Kind::kSphere;
  s.point = centre;
  s.radius = radius;
  s.object_id = id;
  return s;
}

Solid Solid::Box(const Eigen::Vector3d& centre, const Eigen::Vector3d& half_extents,
                 const Eigen::Matrix3d& world_from_box, uint8_t id) {
  VOXMOCAP_CHECK((half_extents.array() > 0).all(), "Solid::Box: half extents must be positive");
  VOXMOCAP_CHECK((world_from_box.transpose() * world_from_box - Eigen::Matrix3d::Identity()).norm() < 1e-6,
                 "Solid::Box: world_from_box must be a rotation");
  Solid s;
  s.kind = Kind::kBox;
  s.point = centre;
  s.half_extents = half_extents;
  s.world_from_box = world_from_box;
  s.object_id = id;
  return s;
}

Solid Solid::Cylinder(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double radius,
                      uint8_t id) {
  VOXMOCAP_CHECK(radius > 0, "Solid::Cylinder: radius must be positive");
  VOXMOCAP_CHECK((to - from).norm() > 0, "Solid::Cylinder: axis must have non-zero length");
  Solid s;
  s.kind = Kind::kCylinder;
  s.point = from;
  s.vector = to;
  s.radius = radius;
  s.object_id = id;
  return s;
}

double Solid::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const {
  switch (kind) {
    case Kind::kPlane: {
      const double denom = vector.dot(d);
      if (denom == 0) return kInf;
      const double t = vector.dot(point - o) / denom;
      return t > t_min ? t : kInf;
    }
    case Kind::kSphere: {
      const Eigen::Vector3d oc = o - point;
      return SmallestRootAbove(d.dot(d), oc.dot(d), oc.dot(oc) - radius * radius, t_min);
    }
    case Kind::kBox: {
      // Slab test in the box frame.
      const Eigen::Vector3d ob = world_from_box.transpose() * (o - point);
      const Eigen::Vector3d db = world_from_box.transpose() * d;
      double t_near = -kInf, t_far = kInf;
      for (int i = 0; i < 3; ++i) {
        if (db[i] == 0) {
          if (std::abs(ob[i]) > half_extents[i]) return kInf;
          continue;
        }
        double t0 = (-half_extents[i] - ob[i]) / db[i];
        double t1 = (half_extents[i] - ob[i]) / db[i];
        if (t0 > t1) std::swap(t0, t1);
        t_near = std::max(t_near, t0);
        t_far = std::min(t_far, t1);
      }
      if (t_near > t_far) return kInf;
      if (t_near > t_min) return t_near;
      if (t_far > t_min) return t_far;
      return kInf;
    }
    case Kind::kCylinder: {
      const Eigen::Vector3d axis = vector - point;
      const double len = axis.norm();
      const Eigen::Vector3d a = axis / len;
      const Eigen::Vector3d oc = o - point;
      // Side: the components perpendicular to the axis.
      const Eigen::Vector3d dp = d - d.dot(a) * a;
      const Eigen::Vector3d op = oc - oc.dot(a) * a;
      double best = kInf;
      const double qa = dp.dot(dp), qb = op.dot(dp), qc = op.dot(op) - radius * radius;
      const double disc = qb * qb - qa * qc;
      if (qa > 0 && disc >= 0) {
        const double s = std::sqrt(disc);
        for (double t : {(-qb - s) / qa, (-qb + s) / qa}) {
          if (t <= t_min) continue;
          const double h = (oc + t * d).dot(a);
          if (h >= 0 && h <= len) {
            best = std::min(best, t);
            break;
          }
        }
      }
      // Caps.
      const double da = d.dot(a);
      if (da != 0) {
        for (double h : {0.0, len}) {
          const double t = (h - oc.dot(a)) / da;
          if (t <= t_min || t >= best) continue;
          const Eigen::Vector3d q = oc + t * d - h * a;
          if (q.squaredNorm() <= radius * radius) best = t;
        }
      }
      return best;
    }
  }
  return kInf;
}

bool Solid::Contains(const Eigen::Vector3d& p) const {
  switch (kind) {
    case Kind::kPlane:
      return vector.dot(p - point) <= 0;
    case Kind::kSphere:
      return (p - point).squaredNorm() <= radius * radius;
    case Kind::kBox: {
      const Eigen::Vector3d q = world_from_box.transpose() * (p - point);
      return (q.cwiseAbs().array() <= half_extents.array()).all();
    }
    case Kind::kCylinder: {
      const Eigen::Vector3d axis = vector - point;
      const double len = axis.norm();
      const Eigen::Vector3d a = axis / len;
      const double h = (p - point).dot(a);
      if (h < 0 || h > len) return false;
      return (p - point - h * a).squaredNorm() <= radius * radius;
    }
  }
  return false;
}

double Solid::Volume() const {
  switch (kind) {
    case Kind::kPlane:
      return kInf;
    case Kind::kSphere:
      return 4.0 / 3.0 * M_PI * radius * radius * radius;
    case Kind::kBox:
      return 8.0 * half_extents.prod();
    case Kind::kCylinder:
      return M_PI * radius * radius * (vector - point).norm();
  }
  return 0;
}

double AnalyticScene::FirstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                               uint8_t* id) const {
  double best = kInf;
  uint8_t best_id = 0;
  for (const Solid& s : solids) {
    const double t = s.Intersect(origin, dir, 1e-9);
    if (t < best) {
      best = t;
      best_id = s.object_id;
    }
  }
  if (id) *id = best_id;
  return best;
}

void AnalyticScene::Render(const Sensor& sensor, double max_range_m,
                           std::vector<uint16_t>* depth_mm, std::vector<uint8_t>* object_ids) const {
  const Intrinsics& k = sensor.intrinsics;
  k.Validate("render sensor '" + sensor.name + "'");
  VOXMOCAP_CHECK(max_range_m > 0 && max_range_m < 65.535, "Render: max_range_m must be in (0, 65.535)");
  const size_t pixels = static_cast<size_t>(k.width) * k.height;
  depth_mm->assign(pixels, 0);
  object_ids->assign(pixels, 0);
  const Eigen::Matrix3d r = sensor.world_from_camera.block<3, 3>(0, 0);
  const Eigen::Vector3d origin = sensor.world_from_camera.block<3, 1>(0, 3);
#pragma omp parallel for schedule(dynamic, 8)
  for (int row = 0; row < k.height; ++row) {
    for (int col = 0; col < k.width; ++col) {
      const Eigen::Vector2d xy = k.Unproject(col, row);
      // With the camera ray scaled to z = 1, the ray parameter is the depth itself.
      const Eigen::Vector3d dir = r * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
      uint8_t id = 0;
      const double z = FirstHit(origin, dir, &id);
      if (!(z <= max_range_m)) continue;
      const size_t i = static_cast<size_t>(row) * k.width + col;
      (*depth_mm)[i] = static_cast<uint16_t>(std::lround(z * 1000.0));
      (*object_ids)[i] = id;
    }
  }
}

}  // namespace voxmocap
