#include "voxmocap/pipeline/warm_up.h"

#include <Eigen/Dense>

#include "voxmocap/core/check.h"
#include "voxmocap/render/analytic_scene.h"

namespace voxmocap {

Eigen::Vector2d WhereTheRigLooks(const Rig& rig) {
  VOXMOCAP_CHECK(!rig.sensors.empty(), "warm-up: the rig has no sensor");
  // sum (I - a a^T) p = sum (I - a a^T) c over the sensors' centres c and axes a.
  Eigen::Matrix3d lhs = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const Sensor& s : rig.sensors) {
    const Eigen::Vector3d axis = s.world_from_camera.block<3, 1>(0, 2).normalized();
    const Eigen::Matrix3d off_axis = Eigen::Matrix3d::Identity() - axis * axis.transpose();
    lhs += off_axis;
    rhs += off_axis * s.CameraCentreWorld();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(lhs, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (rig.sensors.size() >= 2 && sv(2) > 1e-3 * sv(0)) {
    const Eigen::Vector3d p = svd.solve(rhs);
    if (p.allFinite()) return p.head<2>();
  }
  const Sensor& first = rig.sensors.front();
  return (first.CameraCentreWorld() + 2.5 * first.world_from_camera.block<3, 1>(0, 2).normalized()).head<2>();
}

std::vector<std::vector<uint16_t>> StandInFrameSet(const Rig& rig,
                                                   const std::vector<std::vector<uint16_t>>& backgrounds_mm) {
  VOXMOCAP_CHECK(backgrounds_mm.size() == rig.sensors.size(),
                 "warm-up: " << backgrounds_mm.size() << " backgrounds for " << rig.sensors.size() << " sensors");
  const Eigen::Vector2d at = WhereTheRigLooks(rig);
  const double x = at.x(), y = at.y();
  const uint8_t id = 1;
  AnalyticScene person;
  person.solids = {
      Solid::Cylinder({x, y - 0.1, 0.05}, {x, y - 0.1, 0.85}, 0.07, id),  // legs
      Solid::Cylinder({x, y + 0.1, 0.05}, {x, y + 0.1, 0.85}, 0.07, id),
      Solid::Cylinder({x, y, 0.85}, {x, y, 1.45}, 0.16, id),  // trunk
      Solid::Cylinder({x, y - 0.24, 0.85}, {x, y - 0.22, 1.42}, 0.045, id),  // arms
      Solid::Cylinder({x, y + 0.24, 0.85}, {x, y + 0.22, 1.42}, 0.045, id),
      Solid::Sphere({x, y, 1.59}, 0.11, id),  // head
  };
  std::vector<std::vector<uint16_t>> out(rig.sensors.size());
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    const Intrinsics& k = rig.sensors[s].intrinsics;
    const size_t n = static_cast<size_t>(k.width) * k.height;
    VOXMOCAP_CHECK(backgrounds_mm[s].size() == n, "warm-up: sensor '" << rig.sensors[s].name
                                                                      << "': the background is not of its image size");
    std::vector<uint16_t> depth;
    std::vector<uint8_t> ids;
    person.Render(rig.sensors[s], 8.0, &depth, &ids);
    out[s] = backgrounds_mm[s];
    for (size_t i = 0; i < n; ++i) {
      if (depth[i] != 0 && (out[s][i] == 0 || depth[i] < out[s][i])) out[s][i] = depth[i];
    }
  }
  return out;
}

void WarmUp(const SkeletonPipeline& pipeline, const std::vector<std::vector<uint16_t>>& stand_in, int times) {
  const Rig& rig = pipeline.rig();
  VOXMOCAP_CHECK(stand_in.size() == rig.sensors.size(),
                 "warm-up: " << stand_in.size() << " images for " << rig.sensors.size() << " sensors");
  std::vector<DepthView> views;
  for (size_t s = 0; s < stand_in.size(); ++s) {
    const Intrinsics& k = rig.sensors[s].intrinsics;
    VOXMOCAP_CHECK(stand_in[s].size() == static_cast<size_t>(k.width) * k.height,
                   "warm-up: sensor '" << rig.sensors[s].name << "': the image is not of its size");
    views.push_back({stand_in[s].data(), k.width, k.height});
  }
  for (int i = 0; i < times; ++i) pipeline.Process(views);
}

}  // namespace voxmocap
