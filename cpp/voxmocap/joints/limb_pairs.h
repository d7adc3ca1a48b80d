// Left and right limbs after mean shift. The forest tells a knee or a foot from the rest of
// the body well, but left from right less well: far from the position tests' reach, with the
// legs in line, it often labels both feet (or both knees) with one side's part. Mean shift
// then puts both joints of the pair on the same limb, within a few cm of each other, while
// the true joints lie 20-40 cm apart (session 5, the demo's held-out set: 24 of 117 frames
// had one foot on the other, 25 one knee on the other). Two rules repair that:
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
// Knees are resolved before feet, so that rule 2 sees the repaired knees.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmocap/core/body_model_tables.h"
#include "voxmocap/joints/mean_shift.h"

namespace voxmocap {

struct LimbPairConfig {
  bool enabled = true;
  double min_separation_m = 0.15;      // a pair's modes closer than this have collapsed onto one limb
  double suppression_radius_m = 0.15;  // the second mode is sought this far from the first
  double min_second_share = 0.2;       // ... and must hold this share of the first's support
  bool feet_follow_knees = true;       // rule 2
  void Validate() const;  // std::invalid_argument naming the field
};

// Repairs the knees and feet of `joints`, which EstimateJoints or EstimateJointsFromParts
// found from the same cells: points N x 3, posteriors N x parts.size() (column c is part
// parts[c]). Joints not found are left alone; so is everything when !config.enabled.
void ResolveLimbPairs(const float* points_m, const float* posteriors, int64_t n, const std::vector<int>& parts,
                      const MeanShiftConfig& mean_shift, const LimbPairConfig& config,
                      std::array<JointEstimate, kNumJoints>* joints);

// The same for posteriors of every part (N x kNumParts).
void ResolveLimbPairs(const float* points_m, const float* posteriors, int64_t n, const MeanShiftConfig& mean_shift,
                      const LimbPairConfig& config, std::array<JointEstimate, kNumJoints>* joints);

}  // namespace voxmocap
