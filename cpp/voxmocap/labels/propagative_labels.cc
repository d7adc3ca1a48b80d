#include "voxmocap/labels/propagative_labels.h"

#include <cmath>
#include <limits>
#include <queue>

#include "voxmocap/core/check.h"

namespace voxmocap {

Eigen::Vector3d SkeletonPointWorld(const SkeletonPoint& p, const std::array<Eigen::Vector3d, kNumJoints>& j) {
  return j[p.a] + p.t * (j[p.b] - j[p.a]);
}

PropagatedLabels PropagateLabels(const CarveResult& carved, const std::array<Eigen::Vector3d, kNumJoints>& joints,
                                 const PropagationConfig& config) {
  const GridSpec& g = carved.grid;
  g.Validate();
  VOXMOCAP_CHECK(carved.occupancy.size() == static_cast<size_t>(g.NumVoxels()),
                 "propagate_labels: occupancy size does not match the grid");
  VOXMOCAP_CHECK(carved.indices.size() % 3 == 0, "propagate_labels: indices must be (N, 3)");
  VOXMOCAP_CHECK(std::isfinite(config.max_seed_distance_m) && config.max_seed_distance_m >= 0,
                 "propagate_labels: max_seed_distance_m must be >= 0");
  const int64_t n = carved.NumOccupied();
  const Eigen::Vector3i size = g.size_vox;
  // Occupied voxel number of each grid cell (-1 = empty).
  std::vector<int32_t> slot(g.NumVoxels(), -1);
  for (int64_t v = 0; v < n; ++v) {
    const int32_t* ijk = &carved.indices[3 * v];
    VOXMOCAP_CHECK(ijk[0] >= 0 && ijk[1] >= 0 && ijk[2] >= 0 && ijk[0] < size.x() && ijk[1] < size.y() &&
                       ijk[2] < size.z(),
                   "propagate_labels: voxel " << v << " lies outside the grid");
    slot[g.Linear(ijk[0], ijk[1], ijk[2])] = static_cast<int32_t>(v);
  }

  PropagatedLabels out;
  out.parts.assign(n, 0);
  out.distance_m.assign(n, std::numeric_limits<float>::infinity());
  using Item = std::pair<float, int32_t>;  // (distance, voxel)
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  auto voxel_of = [&](const Eigen::Vector3d& p, Eigen::Vector3i* ijk) {
    const Eigen::Vector3d f = (p - g.origin_m) / g.voxel_size_m;
    if (!(f.array() >= 0).all() || !(f.array() < size.cast<double>().array()).all()) return false;
    *ijk = f.array().floor().cast<int>();
    return true;
  };
  auto seed = [&](int32_t v, int part, float d) {
    // Earlier parts keep a shared seed voxel: joint regions come first in the table.
    if (out.parts[v] != 0 && out.distance_m[v] <= d) return;
    out.parts[v] = static_cast<uint8_t>(part);
    out.distance_m[v] = d;
    ++out.seeds_per_part[part];
    queue.push({d, v});
  };

  for (int part = 1; part < kNumParts; ++part) {
    const BodyPart& bp = kBodyParts[part];
    const Eigen::Vector3d a = SkeletonPointWorld(bp.anchor_from, joints);
    const Eigen::Vector3d b = SkeletonPointWorld(bp.anchor_to, joints);
    if (!a.allFinite() || !b.allFinite()) continue;
    // Every occupied voxel the anchor segment passes through (sampled at half a voxel).
    const int steps = std::max(1, static_cast<int>(std::ceil(2.0 * (b - a).norm() / g.voxel_size_m)));
    bool seeded = false;
    for (int s = 0; s <= steps; ++s) {
      Eigen::Vector3i ijk;
      if (!voxel_of(a + (b - a) * (double(s) / steps), &ijk)) continue;
      const int32_t v = slot[g.Linear(ijk.x(), ijk.y(), ijk.z())];
      if (v < 0) continue;
      seed(v, part, 0.0f);
      seeded = true;
    }
    if (seeded) continue;
    // The anchor misses the carved body (a noisy hole, a thin limb): the nearest occupied
    // voxel to the anchor's middle, if close enough, carries the seed at its distance.
    const Eigen::Vector3d mid = 0.5 * (a + b);
    const int r = static_cast<int>(std::ceil(config.max_seed_distance_m / g.voxel_size_m));
    Eigen::Vector3i c;
    const Eigen::Vector3d f = (mid - g.origin_m) / g.voxel_size_m;
    c = f.array().floor().cast<int>();
    double best = config.max_seed_distance_m;
    int32_t best_v = -1;
    for (int dx = -r; dx <= r; ++dx)
      for (int dy = -r; dy <= r; ++dy)
        for (int dz = -r; dz <= r; ++dz) {
          const Eigen::Vector3i q = c + Eigen::Vector3i(dx, dy, dz);
          if ((q.array() < 0).any() || (q.array() >= size.array()).any()) continue;
          const int32_t v = slot[g.Linear(q.x(), q.y(), q.z())];
          if (v < 0) continue;
          const double d = (g.Centre(q.x(), q.y(), q.z()) - mid).norm();
          if (d <= best) {
            best = d;
            best_v = v;
          }
        }
    if (best_v >= 0) seed(best_v, part, static_cast<float>(best));
  }

  // Multi-source Dijkstra through the 26-neighbourhood, steps weighted by their length.
  const float h = static_cast<float>(g.voxel_size_m);
  const float step_length[4] = {0.0f, h, h * std::sqrt(2.0f), h * std::sqrt(3.0f)};
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > out.distance_m[v]) continue;
    const int32_t* ijk = &carved.indices[3 * v];
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const int x = ijk[0] + dx, y = ijk[1] + dy, z = ijk[2] + dz;
          if ((dx | dy | dz) == 0 || x < 0 || y < 0 || z < 0 || x >= size.x() || y >= size.y() || z >= size.z())
            continue;
          const int32_t u = slot[g.Linear(x, y, z)];
          if (u < 0) continue;
          const float nd = d + step_length[std::abs(dx) + std::abs(dy) + std::abs(dz)];
          if (nd < out.distance_m[u]) {
            out.distance_m[u] = nd;
            out.parts[u] = out.parts[v];
            queue.push({nd, u});
          }
        }
  }
  return out;
}

}  // namespace voxmocap
