#include "voxmocap/forest/voxel_feature.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "voxmocap/carve/voxel_grid.h"
#include "voxmocap/core/check.h"

namespace voxmocap::forest {

void OccupancyView::Validate(const char* what, bool dense_only) const {
  VOXMOCAP_CHECK(data != nullptr, what << ": no occupancy data");
  VOXMOCAP_CHECK(!dense_only || columns == nullptr,
                 what << ": needs the occupancy in one block, got a view of mapped columns");
  VOXMOCAP_CHECK((size_vox.array() > 0).all(), what << ": grid size must be positive, got " << size_vox.transpose());
  VOXMOCAP_CHECK(static_cast<int64_t>(size_vox.x()) * size_vox.y() * size_vox.z() <= kMaxVoxels,
                 what << ": grid " << size_vox.transpose() << " is larger than " << kMaxVoxels << " voxels");
}

void ValidateTrainingFrames(const std::vector<VoxelTrainingFrame>& frames, int num_classes, bool needs_reference) {
  VOXMOCAP_CHECK(!frames.empty(), "train: no training frames");
  VOXMOCAP_CHECK(frames.size() < std::numeric_limits<uint32_t>::max(), "train: too many frames");
  for (size_t f = 0; f < frames.size(); ++f) {
    const VoxelTrainingFrame& fr = frames[f];
    const std::string what = "frames[" + std::to_string(f) + "]";
    fr.occupancy.Validate(what.c_str());
    VOXMOCAP_CHECK(!needs_reference || fr.occupancy.has_reference,
                   what << ": position tests need the grid's position reference (PositionReference)");
    VOXMOCAP_CHECK(((fr.occupancy.reference_vox.array() >= -kMaxPositionOrigin) &&
                    (fr.occupancy.reference_vox.array() <= kMaxPositionOrigin)).all(),
                   what << ": position reference " << fr.occupancy.reference_vox.transpose() << " is beyond +-"
                        << kMaxPositionOrigin << " voxels");
    VOXMOCAP_CHECK(fr.num_voxels >= 1 && fr.indices != nullptr && fr.labels != nullptr,
                   what << ": no training voxels");
    const Eigen::Vector3i& n = fr.occupancy.size_vox;
    for (int64_t i = 0; i < fr.num_voxels; ++i) {
      const int32_t* v = fr.indices + 3 * i;
      VOXMOCAP_CHECK(v[0] >= 0 && v[0] < n.x() && v[1] >= 0 && v[1] < n.y() && v[2] >= 0 && v[2] < n.z(),
                     what << ": voxel " << i << " (" << v[0] << ", " << v[1] << ", " << v[2]
                          << ") is outside the grid " << n.transpose());
      VOXMOCAP_CHECK(fr.occupancy.Occupied(v[0], v[1], v[2]),
                     what << ": voxel " << i << " (" << v[0] << ", " << v[1] << ", " << v[2] << ") is not occupied");
      VOXMOCAP_CHECK(fr.labels[i] < num_classes, what << ": voxel " << i << " has label " << int{fr.labels[i]}
                                                      << ", expected < " << num_classes);
    }
  }
}

OccupancyBits::OccupancyBits(const OccupancyView& grid, bool mirror_x)
    : size_(grid.size_vox), words_per_column_((grid.size_vox.z() + 63) / 64) {
  grid.Validate("occupancy bits", true);
  words_.assign(static_cast<size_t>(size_.x()) * size_.y() * words_per_column_, 0);
  const int64_t columns = static_cast<int64_t>(size_.x()) * size_.y();
  for (int64_t c = 0; c < columns; ++c) {
    const int64_t x = c / size_.y(), y = c % size_.y();
    const int64_t source = (mirror_x ? size_.x() - 1 - x : x) * size_.y() + y;
    const uint8_t* column = grid.data + source * size_.z();
    uint64_t* out = words_.data() + c * words_per_column_;
    for (int z = 0; z < size_.z(); ++z) out[z >> 6] |= static_cast<uint64_t>(column[z] != 0) << (z & 63);
  }
}

VoxelFeatureKind::VoxelFeatureKind(const std::vector<VoxelTrainingFrame>& frames, int window_vox,
                                   double position_share, double voxel_size_m)
    : frames_(frames), half_window_(window_vox / 2), position_share_(position_share), voxels_per_m_(1.0 / voxel_size_m) {
  bits_.reserve(frames.size());
  references_.reserve(frames.size());
  for (const auto& f : frames) {
    bits_.emplace_back(f.occupancy, f.mirror_x);
    references_.push_back(f.occupancy.reference_vox);
  }
}

VoxelFeatureKind::Candidate VoxelFeatureKind::DrawPosition(SplitMix64& rng) const {
  // 32 bins of 1, 2, 4 or 8 voxels (32 cm to 2.56 m at 1 cm), centred anywhere a body is:
  // within half a metre of the pivot across and along, between the floor and 2 m up.
  Candidate c;
  c.d.fill(0);
  c.axis = static_cast<int8_t>(rng.Below(3));
  const int shift = static_cast<int>(rng.Below(4));
  const double lo_m = c.axis == 2 ? 0.0 : -0.5, hi_m = c.axis == 2 ? 2.0 : 0.5;
  const int centre = static_cast<int>(rng.Between(static_cast<int64_t>(std::lround(lo_m * voxels_per_m_)),
                                                  static_cast<int64_t>(std::lround(hi_m * voxels_per_m_))));
  const int lo = centre - (kPositionNumBins << shift) / 2;
  c.d[0] = static_cast<int16_t>(std::clamp(lo, -kMaxPositionOrigin, kMaxPositionOrigin));
  c.d[1] = static_cast<int16_t>(shift);
  return c;
}

void VoxelFeatureKind::BuildSamples(double fraction, uint64_t seed) {
  samples_.clear();
  labels_.clear();
  uint64_t total = 0;
  for (const auto& fr : frames_) {
    total += static_cast<uint64_t>(std::max<int64_t>(1, std::llround(fraction * fr.num_voxels)));
  }
  // Sample ids are uint32 in the trainer.
  VOXMOCAP_CHECK(total < std::numeric_limits<uint32_t>::max(),
                 "train: " << total << " training samples, more than 2^32 - 1");
  samples_.reserve(total);
  labels_.reserve(total);
  for (size_t f = 0; f < frames_.size(); ++f) {
    const VoxelTrainingFrame& fr = frames_[f];
    const int64_t k = std::min<int64_t>(fr.num_voxels, std::max<int64_t>(1, std::llround(fraction * fr.num_voxels)));
    SplitMix64 rng(MixSeed(seed, f));
    SelectionSample(static_cast<uint64_t>(fr.num_voxels), static_cast<uint64_t>(k), rng, [&](uint64_t i) {
      const int32_t* v = fr.indices + 3 * i;
      const int32_t x = fr.mirror_x ? fr.occupancy.size_vox.x() - 1 - v[0] : v[0];
      samples_.push_back({static_cast<uint32_t>(f), x, v[1], v[2]});
      labels_.push_back(fr.labels[i]);
    });
  }
}

}  // namespace voxmocap::forest
