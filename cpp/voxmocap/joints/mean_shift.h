// Joints from labelled cells by mean shift (paper, section IV.C), with the paper's
// shrinking window: start from the weighted barycentre with the largest window, shrink it
// by a fraction while the cloud under it grows more compact, and step back when
// compactness drops, until the target size. Works on voxels (the fused method) and on
// back-projected pixels (the single-sensor baseline) alike. The fast version iterates each
// window over the cells near it only (a subset in the cloud's order, rebuilt as the window
// moves or shrinks): the same cells summed in the same order, so the reference's result to
// the bit, about half the time on a carved person.
#pragma once

#include <array>
#include <memory>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/body_model_tables.h"

namespace voxmocap {

struct MeanShiftConfig {
  double start_radius_m = 0.40;   // the first window: most of a body part's cloud
  double target_radius_m = 0.06;  // the smallest window
  double shrink = 0.75;           // each step multiplies the radius by this
  // Step back when the weight density under the window falls below this share of the
  // previous window's (a cloud that is empty inside).
  double min_density_ratio = 0.9;
  int max_iterations = 30;        // mean-shift iterations per window size
  double tolerance_m = 1e-4;      // convergence of one window's mean shift
  float min_weight = 0.05f;       // cells whose weight for the joint is below this are ignored
  // A joint whose final window holds less weight than this (in cells, e.g. voxels at full
  // posterior) is reported missing rather than guessed.
  double min_support = 20.0;
  // Windows at least coarse_min_radius_m wide shift over the cells pooled into cubes of
  // coarse_cell_m (on the world lattice; each cube's weighted centroid carrying its summed
  // weight) instead of over every cell: such a window spans thousands of cells whose
  // pooled first moments give nearly the same mean, at a fraction of the cost. Smaller
  // windows use the cells themselves. coarse_cell_m = 0: never pooled.
  double coarse_cell_m = 0.03;
  double coarse_min_radius_m = 0.12;

  void Validate() const;
};

struct JointEstimate {
  Eigen::Vector3d position_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  bool found = false;
  double support = 0.0;     // weight inside the final window
  double confidence = 0.0;  // support / the joint's total weight: how much of the cloud agrees
  double radius_m = 0.0;    // the final window
};

// The mode of weighted points (N x 3 world metres, N weights). cell_voxels, here and below:
// if not null, how many voxels each cell stands for (a block of voxels that share one row of
// posteriors, at their centroid): the cell weighs weights[i] x cell_voxels[i] in the sums,
// while min_weight still applies to weights[i], a voxel's weight; null: one voxel a cell.
JointEstimate MeanShiftMode(const float* points_m, const float* weights, int64_t n, const MeanShiftConfig& config,
                            const float* cell_voxels = nullptr);

// A cell's weight in the sums: its (voxel's) weight times the voxels it stands for.
inline double CellWeight(float weight, const float* cell_voxels, int64_t i) {
  return cell_voxels ? static_cast<double>(weight) * cell_voxels[i] : static_cast<double>(weight);
}

// All 13 joints from cells with part posteriors (N x num_parts, rows summing to ~1): joint j
// is fed by the parts of the table whose feeds_joint is j. The cells are read once, each
// joint's candidates (weight >= min_weight) gathered, and joints shared between the cores.
std::array<JointEstimate, kNumJoints> EstimateJoints(const float* points_m, const float* posteriors, int64_t n,
                                                     int num_parts, const MeanShiftConfig& config = {});

// Each joint's cells as its mean shift takes them (weight >= min_weight, in cell order), with
// the config they were gathered for: what EstimateJointsFromParts runs mean shift on, and
// what a repair that looks at one joint's cells again (limb_repair.h) reads instead of every
// cell's posteriors. Move-only; made by GatherJointCells.
class JointCells {
 public:
  JointCells();
  ~JointCells();
  JointCells(JointCells&&) noexcept;
  JointCells& operator=(JointCells&&) noexcept;

  bool empty() const { return clouds_ == nullptr; }
  // Every joint's mode, the joints shared between the cores (empty cells: none found).
  std::array<JointEstimate, kNumJoints> Modes() const;
  // The mode of `joint`'s cells strictly within reach of `from` (squared distances in float,
  // as the points are); not found when none is.
  JointEstimate ModeWithinReach(int joint, const Eigen::Vector3d& from, double reach) const;

 private:
  friend JointCells GatherJointCells(const float*, const float*, int64_t, const std::vector<int>&,
                                     const MeanShiftConfig&, const float*);
  struct Clouds;
  std::unique_ptr<Clouds> clouds_;
};

// The cells of every joint from cells with the posteriors of some parts (N x parts.size();
// column c is part parts[c], ids increasing), read once: joint j is fed by the parts whose
// feeds_joint is j, its weight their sum.
JointCells GatherJointCells(const float* points_m, const float* posteriors, int64_t n, const std::vector<int>& parts,
                            const MeanShiftConfig& config, const float* cell_voxels = nullptr);

// The same as EstimateJoints from the posteriors of some parts only (as GatherJointCells):
// parts left out weigh nothing, so the joints equal EstimateJoints' whenever every part
// that feeds a joint is among them. keep: if not null, receives the joints' cells.
std::array<JointEstimate, kNumJoints> EstimateJointsFromParts(const float* points_m, const float* posteriors,
                                                              int64_t n, const std::vector<int>& parts,
                                                              const MeanShiftConfig& config = {},
                                                              JointCells* keep = nullptr,
                                                              const float* cell_voxels = nullptr);

// Cells pooled as MeanShiftConfig::coarse_cell_m says: per occupied cube of the world
// lattice (floor(p / cell_m)), in the order of the cube's first cell, the weighted centroid
// of its cells (double sums in cell order) and their summed weight. Cells under no weight
// (usable as mean shift says: weight >= min_weight and > 0) are left out.
void PoolCells(const float* points_m, const float* weights, int64_t n, float min_weight, double cell_m,
               std::vector<double>* pooled_xyz, std::vector<double>* pooled_weights);

// The plain implementation the fast one is tested against: every cell every iteration
// (every pooled cell for the windows that pool).
JointEstimate MeanShiftModeReference(const float* points_m, const float* weights, int64_t n,
                                     const MeanShiftConfig& config);

}  // namespace voxmocap
