// The joint and body-part tables: the one definition of the skeleton and of the parts the
// forest labels. Python reads these same tables through voxmocap._core (voxmocap.skeleton).
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace voxmocap {

// The paper's Table II order. Left/right are the subject's own.
enum Joint : int {
  kHead = 0,
  kRShoulder,
  kRElbow,
  kRWrist,
  kLShoulder,
  kLElbow,
  kLWrist,
  kRHip,
  kRKnee,
  kRFoot,
  kLHip,
  kLKnee,
  kLFoot,
};
constexpr int kNumJoints = 13;
extern const std::array<const char*, kNumJoints> kJointNames;

// The next joint up each limb (elbow for a wrist, knee for a foot, shoulder or hip for an
// elbow or knee); -1 for the head, shoulders and hips. The learnt joint corrections pull
// a mode towards it (pipeline/skeleton_pipeline.h, python/voxmocap/tracking/joint_corrections.py).
constexpr std::array<int, kNumJoints> kJointParent = {
    -1, -1, kRShoulder, kRElbow, -1, kLShoulder, kLElbow, -1, kRHip, kRKnee, -1, kLHip, kLKnee};

// The next joint down each limb (kJointParent's inverse: the limbs are chains); -1 for the
// head, wrists and feet. The corrections pull a middle joint towards it too.
constexpr std::array<int, kNumJoints> kJointChild = {
    -1, kRElbow, kRWrist, -1, kLElbow, kLWrist, -1, kRKnee, kRFoot, -1, kLKnee, kLFoot, -1};
static_assert([] {
  for (int j = 0; j < kNumJoints; ++j) {
    if (kJointChild[j] >= 0 && kJointParent[kJointChild[j]] != j) return false;
    if (kJointParent[j] >= 0 && kJointChild[kJointParent[j]] != j) return false;
  }
  return true;
}(), "kJointChild must be kJointParent's inverse");

// A point of the skeleton from which a part's labels grow: the joint `a` itself
// (b == a, t == 0) or the point a + t (b - a) on the segment between two joints.
struct SkeletonPoint {
  int a;
  int b;
  double t;
};

struct BodyPart {
  const char* name;
  std::array<uint8_t, 3> rgb;  // display colour
  int feeds_joint;             // the joint this part's voxels vote for; -1 for none
  SkeletonPoint anchor_from;   // the part's seed: the segment anchor_from..anchor_to
  SkeletonPoint anchor_to;
};

// Part 0 is background/unknown; 1..13 are the regions around the 13 joints (part j + 1
// feeds joint j); the rest are the "supernumerary" parts between them (paper, VI.A): they
// vote for no joint, and keep voxels far from a joint out of its mean shift.
constexpr int kBackgroundPart = 0;
constexpr int kNumParts = 27;
extern const std::array<BodyPart, kNumParts> kBodyParts;

// JSON form of both tables (what voxmocap.skeleton exposes and the model file embeds).
std::string BodyTablesToJson();

}  // namespace voxmocap
