#include "voxmocap/labels/propagative_labels.h"

#include <gtest/gtest.h>

#include "voxmocap/render/analytic_scene.h"

namespace voxmocap {
namespace {

// A stick-figure body of capsule-like solids, voxelised directly (no carving), facing -Y
// with its left at +X, the right hand held just beside the belly.
struct Body {
  std::array<Eigen::Vector3d, kNumJoints> joints;
  std::vector<Solid> solids;
};

Body HandOnHipBody() {
  Body b;
  auto& j = b.joints;
  j[kHead] = {0, 0, 1.62};
  j[kRShoulder] = {-0.19, 0, 1.40};
  j[kLShoulder] = {0.19, 0, 1.40};
  j[kRElbow] = {-0.26, 0, 1.22};
  j[kRWrist] = {-0.22, 0, 1.02};  // the hand rests against the right side of the belly
  j[kLElbow] = {0.45, 0, 1.40};
  j[kLWrist] = {0.70, 0, 1.40};
  j[kRHip] = {-0.10, 0, 0.92};
  j[kLHip] = {0.10, 0, 0.92};
  j[kRKnee] = {-0.10, 0, 0.50};
  j[kLKnee] = {0.10, 0, 0.50};
  j[kRFoot] = {-0.10, 0, 0.08};
  j[kLFoot] = {0.10, 0, 0.08};
  auto limb = [&](int a, int c, double r) { b.solids.push_back(Solid::Cylinder(j[a], j[c], r, 1)); };
  b.solids.push_back(Solid::Sphere(j[kHead], 0.10, 1));
  b.solids.push_back(Solid::Cylinder({0, 0, 0.90}, {0, 0, 1.50}, 0.16, 1));  // torso, 16 cm radius
  limb(kRShoulder, kRElbow, 0.045);
  limb(kRElbow, kRWrist, 0.04);
  // The hand, 1.5 cm from the torso: near in a straight line, far along the body.
  b.solids.push_back(Solid::Sphere(j[kRWrist] + Eigen::Vector3d(-0.005, 0, -0.04), 0.05, 1));
  limb(kLShoulder, kLElbow, 0.045);
  limb(kLElbow, kLWrist, 0.04);
  limb(kRHip, kRKnee, 0.07);
  limb(kLHip, kLKnee, 0.07);
  limb(kRKnee, kRFoot, 0.05);
  limb(kLKnee, kLFoot, 0.05);
  return b;
}

CarveResult Voxelise(const std::vector<Solid>& solids) {
  CarveResult r;
  r.grid.origin_m = {-0.8, -0.3, 0.0};
  r.grid.size_vox = {160, 60, 180};
  r.grid.voxel_size_m = 0.01;
  r.occupancy.assign(r.grid.NumVoxels(), 0);
  for (int x = 0; x < 160; ++x)
    for (int y = 0; y < 60; ++y)
      for (int z = 0; z < 180; ++z) {
        const Eigen::Vector3d c = r.grid.Centre(x, y, z);
        for (const Solid& s : solids) {
          if (s.Contains(c)) {
            r.occupancy[r.grid.Linear(x, y, z)] = 1;
            r.indices.insert(r.indices.end(), {x, y, z});
            break;
          }
        }
      }
  return r;
}

TEST(PropagativeLabels, EveryJointVoxelTakesItsOwnPartAndEveryPartIsSeeded) {
  const Body body = HandOnHipBody();
  const CarveResult carved = Voxelise(body.solids);
  const PropagatedLabels labels = PropagateLabels(carved, body.joints);
  for (int part = 1; part < kNumParts; ++part) EXPECT_GT(labels.seeds_per_part[part], 0) << kBodyParts[part].name;
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Vector3i ijk = ((body.joints[j] - carved.grid.origin_m) / 0.01).array().floor().cast<int>();
    for (int64_t v = 0; v < carved.NumOccupied(); ++v) {
      if (carved.indices[3 * v] == ijk.x() && carved.indices[3 * v + 1] == ijk.y() &&
          carved.indices[3 * v + 2] == ijk.z()) {
        EXPECT_EQ(labels.parts[v], j + 1) << kJointNames[j];
      }
    }
  }
  // Every voxel is reached: the body is one connected piece.
  EXPECT_EQ(std::count(labels.parts.begin(), labels.parts.end(), 0), 0);
}

TEST(PropagativeLabels, TorsoNextToTheHandStaysTorso) {
  const Body body = HandOnHipBody();
  const CarveResult carved = Voxelise(body.solids);
  const PropagatedLabels labels = PropagateLabels(carved, body.joints);
  const Solid torso = Solid::Cylinder({0, 0, 0.90}, {0, 0, 1.50}, 0.16, 1);
  const Eigen::Vector3d hand = body.joints[kRWrist];
  int64_t near_hand = 0, wrong = 0;
  for (int64_t v = 0; v < carved.NumOccupied(); ++v) {
    const Eigen::Vector3d c = carved.grid.Centre(carved.indices[3 * v], carved.indices[3 * v + 1], carved.indices[3 * v + 2]);
    if (!torso.Contains(c) || (c - hand).norm() > 0.10) continue;
    ++near_hand;
    const uint8_t p = labels.parts[v];
    wrong += p == kRWrist + 1 || p == kRElbow + 1 || p == 21 /* r_forearm */;
  }
  EXPECT_GT(near_hand, 300);
  EXPECT_EQ(wrong, 0) << "labels grew from the hand into the touching torso through the air gap";
  // Whereas the nearest joint in a straight line would have given some of them to the wrist.
  int64_t euclid_wrong = 0;
  for (int64_t v = 0; v < carved.NumOccupied(); ++v) {
    const Eigen::Vector3d c = carved.grid.Centre(carved.indices[3 * v], carved.indices[3 * v + 1], carved.indices[3 * v + 2]);
    if (!torso.Contains(c)) continue;
    int nearest = 0;
    for (int j = 1; j < kNumJoints; ++j)
      if ((c - body.joints[j]).norm() < (c - body.joints[nearest]).norm()) nearest = j;
    euclid_wrong += nearest == kRWrist;
  }
  EXPECT_GT(euclid_wrong, 0) << "the test pose should put torso voxels nearer the hand than the hip";
}

TEST(PropagativeLabels, MissingJointsLeaveTheirPartsOut) {
  Body body = HandOnHipBody();
  body.joints[kLWrist] = Eigen::Vector3d::Constant(std::nan(""));
  const CarveResult carved = Voxelise(body.solids);
  const PropagatedLabels labels = PropagateLabels(carved, body.joints);
  EXPECT_EQ(labels.seeds_per_part[kLWrist + 1], 0);
  EXPECT_EQ(labels.seeds_per_part[22 /* l_forearm */], 0);
  EXPECT_EQ(std::count(labels.parts.begin(), labels.parts.end(), kLWrist + 1), 0);
  EXPECT_GT(labels.seeds_per_part[kLElbow + 1], 0);
}

}  // namespace
}  // namespace voxmocap
