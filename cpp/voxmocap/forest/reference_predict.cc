#include <vector>

#include "voxmocap/core/check.h"
#include "voxmocap/forest/predict.h"

namespace voxmocap::forest {

void CheckPredictInputs(const OccupancyView& grid, const int32_t* indices, int64_t n) {
  grid.Validate("predict");
  VOXMOCAP_CHECK(n >= 0, "predict: negative voxel count " << n);
  VOXMOCAP_CHECK(n == 0 || indices != nullptr, "predict: no indices");
  const Eigen::Vector3i& s = grid.size_vox;
  for (int64_t i = 0; i < n; ++i) {
    const int32_t* v = indices + 3 * i;
    VOXMOCAP_CHECK(v[0] >= 0 && v[0] < s.x() && v[1] >= 0 && v[1] < s.y() && v[2] >= 0 && v[2] < s.z(),
                   "predict: voxel " << i << " (" << v[0] << ", " << v[1] << ", " << v[2] << ") is outside the grid "
                                     << s.transpose());
  }
}

void CheckPositionReference(bool uses_position, const OccupancyView& grid) {
  VOXMOCAP_CHECK(!uses_position || grid.has_reference,
                 "predict: this model tests positions in the person's frame; give the grid's position reference");
  // Inference adds the reference to a bin origin and subtracts it from a voxel index, both int:
  // bounded so that neither overflows (indices are below 2^27, origins within kMaxPositionOrigin).
  VOXMOCAP_CHECK(!grid.has_reference || ((grid.reference_vox.array() >= -kMaxPositionReference) && (grid.reference_vox.array() <= kMaxPositionReference)).all(),
                 "predict: position reference " << grid.reference_vox.transpose() << " is beyond +-"
                                                << kMaxPositionReference << " voxels");
}

void PredictVoxelsReference(const Forest& forest, const OccupancyView& grid, const int32_t* indices, int64_t n,
                            float* posteriors, uint8_t* labels) {
  forest.Validate();
  VOXMOCAP_CHECK(forest.feature_kind == FeatureKind::kVoxelOccupancy5, "predict: not a voxel-feature forest");
  CheckPredictInputs(grid, indices, n);
  grid.Validate("reference predict", true);
  VOXMOCAP_CHECK(n == 0 || (posteriors != nullptr && labels != nullptr), "reference predict: needs both output buffers");
  CheckPositionReference(forest.UsesPosition(), grid);
  const int C = forest.num_classes;
  const int P = forest.params_per_node;
  std::vector<float> sum(C);
  for (int64_t i = 0; i < n; ++i) {
    const int x = indices[3 * i], y = indices[3 * i + 1], z = indices[3 * i + 2];
    std::fill(sum.begin(), sum.end(), 0.0f);
    for (const Tree& tree : forest.trees) {
      int32_t node = 0;
      while (tree.nodes[node].leaf < 0) {
        const Node& split = tree.nodes[node];
        const int code = VoxelBin(grid, x, y, z, split.test, &tree.params[static_cast<size_t>(node) * P]);
        node = ((split.left_bins >> code) & 1u) ? split.left : split.left + 1;
      }
      const float* row = &tree.leaf_posteriors[static_cast<size_t>(tree.nodes[node].leaf) * C];
      for (int c = 0; c < C; ++c) sum[c] += row[c];
    }
    int best = 0;
    for (int c = 0; c < C; ++c) {
      posteriors[i * C + c] = sum[c] / static_cast<float>(forest.trees.size());
      if (posteriors[i * C + c] > posteriors[i * C + best]) best = c;
    }
    labels[i] = static_cast<uint8_t>(best);
  }
}

}  // namespace voxmocap::forest
