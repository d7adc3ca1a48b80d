#include "voxmocap/core/body_model_tables.h"

#include <nlohmann/json.hpp>

namespace voxmocap {

const std::array<const char*, kNumJoints> kJointNames = {
    "head",    "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow", "l_wrist",
    "r_hip",   "r_knee",     "r_foot",  "l_hip",   "l_knee",     "l_foot",
};

namespace {
constexpr SkeletonPoint At(int joint) { return {joint, joint, 0.0}; }
constexpr SkeletonPoint Between(int a, int b, double t) { return {a, b, t}; }
}  // namespace

// Anchors of the in-between parts are the middle stretch of their bone, so that the
// joint regions at both ends keep the voxels nearest the joints.
const std::array<BodyPart, kNumParts> kBodyParts = {{
    {"background", {0, 0, 0}, -1, At(kHead), At(kHead)},
    {"head", {255, 215, 0}, kHead, At(kHead), At(kHead)},
    {"r_shoulder", {220, 20, 60}, kRShoulder, At(kRShoulder), At(kRShoulder)},
    {"r_elbow", {255, 99, 71}, kRElbow, At(kRElbow), At(kRElbow)},
    {"r_wrist", {255, 160, 122}, kRWrist, At(kRWrist), At(kRWrist)},
    {"l_shoulder", {30, 144, 255}, kLShoulder, At(kLShoulder), At(kLShoulder)},
    {"l_elbow", {0, 191, 255}, kLElbow, At(kLElbow), At(kLElbow)},
    {"l_wrist", {135, 206, 250}, kLWrist, At(kLWrist), At(kLWrist)},
    {"r_hip", {139, 0, 139}, kRHip, At(kRHip), At(kRHip)},
    {"r_knee", {186, 85, 211}, kRKnee, At(kRKnee), At(kRKnee)},
    {"r_foot", {221, 160, 221}, kRFoot, At(kRFoot), At(kRFoot)},
    {"l_hip", {0, 100, 0}, kLHip, At(kLHip), At(kLHip)},
    {"l_knee", {50, 205, 50}, kLKnee, At(kLKnee), At(kLKnee)},
    {"l_foot", {152, 251, 152}, kLFoot, At(kLFoot), At(kLFoot)},
    // Neck: from the head centre towards the middle of the shoulders.
    {"neck", {255, 255, 153}, -1, Between(kHead, kRShoulder, 0.35), Between(kHead, kLShoulder, 0.35)},
    // Torso quadrants: each between its shoulder and the hip on its side.
    {"torso_upper_right", {178, 34, 34}, -1, Between(kRShoulder, kRHip, 0.25), Between(kRShoulder, kLHip, 0.3)},
    {"torso_upper_left", {65, 105, 225}, -1, Between(kLShoulder, kLHip, 0.25), Between(kLShoulder, kRHip, 0.3)},
    {"torso_lower_right", {128, 0, 128}, -1, Between(kRHip, kRShoulder, 0.3), Between(kRHip, kLShoulder, 0.35)},
    {"torso_lower_left", {34, 139, 34}, -1, Between(kLHip, kLShoulder, 0.3), Between(kLHip, kRShoulder, 0.35)},
    {"r_upper_arm", {250, 128, 114}, -1, Between(kRShoulder, kRElbow, 0.3), Between(kRShoulder, kRElbow, 0.7)},
    {"l_upper_arm", {70, 130, 180}, -1, Between(kLShoulder, kLElbow, 0.3), Between(kLShoulder, kLElbow, 0.7)},
    {"r_forearm", {255, 127, 80}, -1, Between(kRElbow, kRWrist, 0.3), Between(kRElbow, kRWrist, 0.7)},
    {"l_forearm", {100, 149, 237}, -1, Between(kLElbow, kLWrist, 0.3), Between(kLElbow, kLWrist, 0.7)},
    {"r_thigh", {153, 50, 204}, -1, Between(kRHip, kRKnee, 0.3), Between(kRHip, kRKnee, 0.7)},
    {"l_thigh", {46, 139, 87}, -1, Between(kLHip, kLKnee, 0.3), Between(kLHip, kLKnee, 0.7)},
    {"r_shin", {218, 112, 214}, -1, Between(kRKnee, kRFoot, 0.3), Between(kRKnee, kRFoot, 0.7)},
    {"l_shin", {144, 238, 144}, -1, Between(kLKnee, kLFoot, 0.3), Between(kLKnee, kLFoot, 0.7)},
}};

std::string BodyTablesToJson() {
  using nlohmann::json;
  json out;
  out["joints"] = json::array();
  for (const char* name : kJointNames) out["joints"].push_back(name);
  auto point = [](const SkeletonPoint& p) {
    return json{{"a", kJointNames[p.a]}, {"b", kJointNames[p.b]}, {"t", p.t}};
  };
  out["parts"] = json::array();
  for (int i = 0; i < kNumParts; ++i) {
    const BodyPart& p = kBodyParts[i];
    out["parts"].push_back({{"id", i},
                            {"name", p.name},
                            {"rgb", p.rgb},
                            {"feeds_joint", p.feeds_joint < 0 ? json(nullptr) : json(kJointNames[p.feeds_joint])},
                            {"anchor_from", point(p.anchor_from)},
                            {"anchor_to", point(p.anchor_to)}});
  }
  return out.dump(2);
}

}  // namespace voxmocap
