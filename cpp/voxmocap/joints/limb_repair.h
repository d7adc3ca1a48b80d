// Limb joints repaired after mean shift: left and right legs, and arms within reach. The
// forest tells a knee or a foot from the rest of the body well, but left from right less
// well: far from the position tests' reach, with the legs in line, it often labels both
// feet (or both knees) with one side's part. Mean shift then puts both joints of the pair
// on the same limb, within a few cm of each other, while the true joints lie 20-40 cm
// apart. Two rules repair that:
//
//  1. Collapsed pair: when the two modes of a pair lie closer than min_separation_m, the two
//     parts' clouds are pooled (either side's posterior counts), the pooled cloud's strongest
//     mode is found, then its second one outside suppression_radius_m of the first; if that
//     holds at least min_second_share of the first's support, the pair takes the two modes,
//     each side the one that holds more of its own part's weight.
//  2. Feet follow the knees: the two feet go to the two knees so that the shins are shortest
//     in sum (legs do not cross at the shin), since the forest's foot sides are the weakest
//     of its labels and the knees', nearer the hips, are surer.
//
// Knees are resolved before feet, so that rule 2 sees the repaired knees. A third rule
// keeps the arm joints within reach of the joint above them:
//
//  3. Arms within reach: each elbow's mode is sought again among the cells within
//     elbow_reach_m of its shoulder's mode, then each wrist's among those within
//     wrist_reach_m of its (new) elbow's. The forest confuses a share of wrist voxels with
//     thighs and forearms, so a wrist's cloud holds a far cluster on the thigh that pulls
//     mean shift away from the hand, above all with the arms in front of the body
//     (punches). A joint whose restricted cloud has no mode keeps its first one. The
//     reaches are the best of those tried on held-out sets (docs/decisions.md).
//
// and a fourth, after it, for the forearm:
//
//  4. Short forearm: a wrist whose mode lies closer than min_forearm_m to its elbow's has
//     been drawn towards the elbow (an adult's forearm is a rigid ~21 cm from joint to
//     joint, the wrist's mode beyond it on the hand) by wrist weight the forest spreads
//     over the forearm on motion it did not see, while the hand at the far end keeps
//     some of it. The wrist moves to that far end: of the cells within wrist_reach_m of
//     the elbow holding at least forearm_end_min_weight of the wrist, those whose distance
//     from the elbow reaches forearm_end_quantile of theirs (counted by voxels) less
//     kForearmEndBandM, their centroid by wrist weight. Its confidence is the share of the
//     wrist's weight within mean shift's smallest window of it, as mean shift's is.
//     Where the mode was right, the far end is less precise (every wrist so: mAP@5cm
//     drops), hence the rule only below the threshold (docs/decisions.md).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmocap/core/body_model_tables.h"
#include "voxmocap/joints/mean_shift.h"

namespace voxmocap {

struct LimbRepairConfig {
  bool enabled = true;
  double min_separation_m = 0.15;      // a pair's modes closer than this have collapsed onto one limb
  double suppression_radius_m = 0.15;  // the second mode is sought this far from the first
  double min_second_share = 0.2;       // ... and must hold this share of the first's support
  bool feet_follow_knees = true;       // rule 2
  double elbow_reach_m = 0.40;         // rule 3: an elbow's cells within this of its shoulder; 0 = off
  double wrist_reach_m = 0.38;         // ... a wrist's within this of its elbow; 0 = off
  double min_forearm_m = 0.22;         // rule 4: a wrist this close to its elbow is drawn to it; 0 = off
  double forearm_end_min_weight = 0.3; // ... the forearm's end among cells of at least this wrist weight
  double forearm_end_quantile = 0.8;   // ... as far from the elbow as this quantile of theirs
  void Validate() const;  // std::invalid_argument naming the field
};

// The band below the quantile whose cells make rule 4's wrist.
inline constexpr double kForearmEndBandM = 0.05;

// Repairs the knees, feet, elbows and wrists of `joints`, which EstimateJoints or EstimateJointsFromParts
// found from the same cells: points N x 3, posteriors N x parts.size() (column c is part
// parts[c]). Joints not found are left alone; so is everything when !config.enabled.
// cells: what EstimateJointsFromParts kept of the same call, or null (rule 3 then gathers
// them again from the posteriors: the same joints, several times dearer). The pipeline and
// _core.estimate_joints pass them. cell_voxels: as mean_shift.h's (the same as the call that
// found the joints).
void RepairLimbJoints(const float* points_m, const float* posteriors, int64_t n, const std::vector<int>& parts,
                      const MeanShiftConfig& mean_shift, const LimbRepairConfig& config,
                      std::array<JointEstimate, kNumJoints>* joints, const JointCells* cells = nullptr,
                      const float* cell_voxels = nullptr);

// The same for posteriors of every part (N x kNumParts).
void RepairLimbJoints(const float* points_m, const float* posteriors, int64_t n, const MeanShiftConfig& mean_shift,
                      const LimbRepairConfig& config, std::array<JointEstimate, kNumJoints>* joints);

}  // namespace voxmocap
