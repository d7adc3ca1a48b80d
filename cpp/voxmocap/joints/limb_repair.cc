#include "voxmocap/joints/limb_repair.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include "voxmocap/core/check.h"

namespace voxmocap {

void LimbRepairConfig::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(min_separation_m) && min_separation_m >= 0,
                 "limb_repair.min_separation_m: must be >= 0");
  VOXMOCAP_CHECK(std::isfinite(suppression_radius_m) && suppression_radius_m > 0,
                 "limb_repair.suppression_radius_m: must be > 0");
  VOXMOCAP_CHECK(min_second_share >= 0 && min_second_share <= 1, "limb_repair.min_second_share: must be in [0, 1]");
  VOXMOCAP_CHECK(std::isfinite(elbow_reach_m) && elbow_reach_m >= 0, "limb_repair.elbow_reach_m: must be >= 0");
  VOXMOCAP_CHECK(std::isfinite(wrist_reach_m) && wrist_reach_m >= 0, "limb_repair.wrist_reach_m: must be >= 0");
  VOXMOCAP_CHECK(std::isfinite(min_forearm_m) && min_forearm_m >= 0, "limb_repair.min_forearm_m: must be >= 0");
  VOXMOCAP_CHECK(forearm_end_min_weight >= 0 && forearm_end_min_weight <= 1,
                 "limb_repair.forearm_end_min_weight: must be in [0, 1]");
  VOXMOCAP_CHECK(forearm_end_quantile >= 0 && forearm_end_quantile <= 1,
                 "limb_repair.forearm_end_quantile: must be in [0, 1]");
}

namespace {

// Each cell's weight for one joint: the sum of the columns whose part feeds it.
std::vector<float> JointWeights(const float* posteriors, int64_t n, const std::vector<int>& parts, int joint) {
  std::vector<int> columns;
  for (size_t c = 0; c < parts.size(); ++c) {
    if (kBodyParts[parts[c]].feeds_joint == joint) columns.push_back(static_cast<int>(c));
  }
  std::vector<float> w(static_cast<size_t>(n), 0.0f);
  const size_t stride = parts.size();
  for (int64_t i = 0; i < n; ++i) {
    float s = 0;
    for (int c : columns) s += posteriors[static_cast<size_t>(i) * stride + c];
    w[i] = s;
  }
  return w;
}

double SquaredDistance(const float* p, const Eigen::Vector3d& x) {
  const double dx = p[0] - x[0], dy = p[1] - x[1], dz = p[2] - x[2];
  return dx * dx + dy * dy + dz * dz;
}

// The weight within radius of x (each cell's times its voxels, with cell_voxels).
double MassNear(const float* points, const std::vector<float>& w, const float* cell_voxels, const Eigen::Vector3d& x,
                double radius) {
  const double r2 = radius * radius;
  double sum = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    if (w[i] > 0 && SquaredDistance(points + 3 * i, x) <= r2) sum += CellWeight(w[i], cell_voxels, static_cast<int64_t>(i));
  }
  return sum;
}

// Rule 1 for the pair (a, b), both found and closer than min_separation_m (the caller
// checks, before gathering the weights); see the header.
void SplitCollapsedPair(const float* points, int64_t n, const std::vector<float>& wa, const std::vector<float>& wb,
                        const float* cell_voxels, const MeanShiftConfig& ms, const LimbRepairConfig& config,
                        JointEstimate* a, JointEstimate* b) {
  std::vector<float> pooled(wa.size());
  for (size_t i = 0; i < pooled.size(); ++i) pooled[i] = wa[i] + wb[i];
  const JointEstimate first = MeanShiftMode(points, pooled.data(), n, ms, cell_voxels);
  if (!first.found) return;
  const double r2 = config.suppression_radius_m * config.suppression_radius_m;
  for (size_t i = 0; i < pooled.size(); ++i) {
    if (SquaredDistance(points + 3 * i, first.position_m) <= r2) pooled[i] = 0;
  }
  const JointEstimate second = MeanShiftMode(points, pooled.data(), n, ms, cell_voxels);
  if (!second.found || second.support < config.min_second_share * first.support) return;
  const double keep = MassNear(points, wa, cell_voxels, first.position_m, first.radius_m) +
                      MassNear(points, wb, cell_voxels, second.position_m, second.radius_m);
  const double swap = MassNear(points, wa, cell_voxels, second.position_m, second.radius_m) +
                      MassNear(points, wb, cell_voxels, first.position_m, first.radius_m);
  *a = keep >= swap ? first : second;
  *b = keep >= swap ? second : first;
}

// Rule 2: the feet to the knees with the shorter shins in sum.
void FeetFollowKnees(std::array<JointEstimate, kNumJoints>* joints) {
  auto& j = *joints;
  if (!(j[kRKnee].found && j[kLKnee].found && j[kRFoot].found && j[kLFoot].found)) return;
  const double kept = (j[kRFoot].position_m - j[kRKnee].position_m).norm() +
                      (j[kLFoot].position_m - j[kLKnee].position_m).norm();
  const double crossed = (j[kLFoot].position_m - j[kRKnee].position_m).norm() +
                         (j[kRFoot].position_m - j[kLKnee].position_m).norm();
  if (crossed < kept) std::swap(j[kRFoot], j[kLFoot]);
}

// Rule 4 for one arm whose wrist lies too near its elbow (the caller checks); see the
// header. Leaves the wrist alone when no cell qualifies.
void SeekForearmEnd(const float* points, const std::vector<float>& w, const float* cell_voxels,
                    const MeanShiftConfig& ms, const LimbRepairConfig& config, const Eigen::Vector3d& elbow,
                    JointEstimate* wrist) {
  const double reach2 = config.wrist_reach_m * config.wrist_reach_m;
  struct Near {
    double distance, voxels;
    size_t cell;
  };
  std::vector<Near> near;
  double total = 0, voxels = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    if (!((w[i] >= ms.min_weight) & (w[i] > 0))) continue;
    total += CellWeight(w[i], cell_voxels, static_cast<int64_t>(i));
    if (w[i] < config.forearm_end_min_weight) continue;
    const double d2 = SquaredDistance(points + 3 * i, elbow);
    if (!(d2 < reach2)) continue;
    const double v = cell_voxels ? cell_voxels[i] : 1.0;
    near.push_back({std::sqrt(d2), v, i});
    voxels += v;
  }
  if (near.empty() || !(total > 0)) return;
  std::sort(near.begin(), near.end(), [](const Near& a, const Near& b) { return a.distance < b.distance; });
  // The quantile of the distances with each cell counted by its voxels.
  double below = 0, quantile = near.back().distance;
  for (const Near& c : near) {
    below += c.voxels;
    if (below >= config.forearm_end_quantile * voxels) {
      quantile = c.distance;
      break;
    }
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double mass = 0;
  for (const Near& c : near) {
    if (c.distance < quantile - kForearmEndBandM) continue;
    const double m = CellWeight(w[c.cell], cell_voxels, static_cast<int64_t>(c.cell));
    const float* p = points + 3 * c.cell;
    sum += m * Eigen::Vector3d(p[0], p[1], p[2]);
    mass += m;
  }
  if (!(mass > 0)) return;
  wrist->position_m = sum / mass;
  wrist->radius_m = ms.target_radius_m;
  // Support and confidence over the cells mean shift would use (weight >= min_weight), as
  // its own are, so that the confidence calibration reads them alike.
  const double window2 = ms.target_radius_m * ms.target_radius_m;
  double support = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    if ((w[i] >= ms.min_weight) & (w[i] > 0) && SquaredDistance(points + 3 * i, wrist->position_m) <= window2) {
      support += CellWeight(w[i], cell_voxels, static_cast<int64_t>(i));
    }
  }
  wrist->support = support;
  wrist->confidence = support / total;
}

}  // namespace

void RepairLimbJoints(const float* points_m, const float* posteriors, int64_t n, const std::vector<int>& parts,
                      const MeanShiftConfig& mean_shift, const LimbRepairConfig& config,
                      std::array<JointEstimate, kNumJoints>* joints, const JointCells* cells,
                      const float* cell_voxels) {
  config.Validate();
  mean_shift.Validate();
  for (size_t c = 0; c < parts.size(); ++c) {
    VOXMOCAP_CHECK(parts[c] >= 0 && parts[c] < kNumParts, "repair_limb_joints: part id out of range");
  }
  if (!config.enabled || n <= 0) return;
  auto& j = *joints;
  for (const auto& [a, b] : {std::pair{kRKnee, kLKnee}, std::pair{kRFoot, kLFoot}}) {
    if (!j[a].found || !j[b].found || (j[a].position_m - j[b].position_m).norm() >= config.min_separation_m) {
      continue;  // the common case: no weights to gather
    }
    SplitCollapsedPair(points_m, n, JointWeights(posteriors, n, parts, a), JointWeights(posteriors, n, parts, b),
                       cell_voxels, mean_shift, config, &j[a], &j[b]);
  }
  if (config.feet_follow_knees) FeetFollowKnees(joints);
  // Rule 3, shoulder to elbow before elbow to wrist, so that a wrist is sought near its
  // repaired elbow.
  const struct {
    int from, joint;
    double reach;
  } arm_links[] = {{kRShoulder, kRElbow, config.elbow_reach_m},
                   {kLShoulder, kLElbow, config.elbow_reach_m},
                   {kRElbow, kRWrist, config.wrist_reach_m},
                   {kLElbow, kLWrist, config.wrist_reach_m}};
  // The two sides of each step on the two cores (each writes only its own joint).
  // Without the cells of the call that found the joints, they are gathered here (a read of
  // every cell's posteriors), only if a link is on.
  JointCells gathered;
  if ((!cells || cells->empty()) && (config.elbow_reach_m > 0 || config.wrist_reach_m > 0)) {
    gathered = GatherJointCells(points_m, posteriors, n, parts, mean_shift, cell_voxels);
    cells = &gathered;
  }
  for (int step = 0; step < 2; ++step) {
#pragma omp parallel for schedule(static, 1) num_threads(2)
    for (int side = 0; side < 2; ++side) {
      const auto& link = arm_links[2 * step + side];
      if (link.reach <= 0 || !j[link.from].found) continue;
      const JointEstimate near = cells->ModeWithinReach(link.joint, j[link.from].position_m, link.reach);
      if (near.found) j[link.joint] = near;
    }
  }
  if (config.min_forearm_m <= 0) return;
  for (const auto& [elbow, wrist] : {std::pair{kRElbow, kRWrist}, std::pair{kLElbow, kLWrist}}) {
    if (!j[elbow].found || !j[wrist].found ||
        (j[elbow].position_m - j[wrist].position_m).norm() >= config.min_forearm_m) {
      continue;  // the common case: no weights to gather
    }
    SeekForearmEnd(points_m, JointWeights(posteriors, n, parts, wrist), cell_voxels, mean_shift, config,
                   j[elbow].position_m, &j[wrist]);
  }
}

void RepairLimbJoints(const float* points_m, const float* posteriors, int64_t n, const MeanShiftConfig& mean_shift,
                      const LimbRepairConfig& config, std::array<JointEstimate, kNumJoints>* joints) {
  std::vector<int> all(kNumParts);
  std::iota(all.begin(), all.end(), 0);
  RepairLimbJoints(points_m, posteriors, n, all, mean_shift, config, joints);
}

}  // namespace voxmocap
