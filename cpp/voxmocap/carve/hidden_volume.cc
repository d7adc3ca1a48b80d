#include "voxmocap/carve/hidden_volume.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "voxmocap/core/check.h"
#include "voxmocap/core/threads.h"

namespace voxmocap {

void RemoveHiddenVolume(const Rig& rig, const std::vector<SensorImages>& images, double max_behind_m, int threads,
                        CarveResult* carved) {
  VOXMOCAP_CHECK(carved != nullptr, "hidden volume: no carving");
  VOXMOCAP_CHECK(std::isfinite(max_behind_m) && max_behind_m > 0,
                 "hidden volume: max_behind_m must be > 0, got " << max_behind_m);
  VOXMOCAP_CHECK(images.size() == rig.sensors.size(),
                 "hidden volume: " << images.size() << " images for " << rig.sensors.size() << " sensors");
  const int64_t n = carved->NumOccupied();
  if (n == 0) return;
  const int num_sensors = static_cast<int>(rig.sensors.size());
  std::vector<carve_detail::VoxelToCamera> to_camera;
  std::vector<uint8_t> distorted(num_sensors);
  for (int s = 0; s < num_sensors; ++s) {
    to_camera.emplace_back(rig.sensors[s].CameraFromWorld().topRows<3>(), carved->grid);
    distorted[s] = rig.sensors[s].intrinsics.HasDistortion();
  }
  const int32_t* idx = carved->indices.data();
  std::vector<uint8_t> keep(static_cast<size_t>(n), 0);
  const int team = ResolveThreads(threads, "hidden volume: threads");
#pragma omp parallel num_threads(team)
  {
    // The sensor that kept the voxel before is asked first: neighbours are seen alike.
    int lead = 0;
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n; ++i) {
      for (int k = 0; k < num_sensors; ++k) {
        const int s = (lead + k) % num_sensors;
        const Eigen::Vector3d p = to_camera[s].At(idx[3 * i], idx[3 * i + 1], idx[3 * i + 2]);
        if (!(p.z() > 0)) continue;
        const Intrinsics& in = rig.sensors[s].intrinsics;
        const Eigen::Vector2d uv = distorted[s] ? in.Project(p) : carve_detail::PinholeUv(in, p);
        int col = 0, row = 0;
        if (!PixelOf(in, uv.x(), uv.y(), &col, &row)) continue;
        const uint16_t mm = images[s].depth.data[static_cast<size_t>(row) * in.width + col];
        if (mm == 0 || p.z() - mm * 1e-3 > max_behind_m) continue;
        keep[i] = 1;
        lead = s;
        break;
      }
    }
  }
  int64_t kept = 0;
  for (int64_t i = 0; i < n; ++i) {
    const int32_t* v = idx + 3 * i;
    if (!keep[i]) {
      carved->occupancy[carved->grid.Linear(v[0], v[1], v[2])] = 0;
      continue;
    }
    if (kept != i) std::copy(v, v + 3, carved->indices.data() + 3 * kept);
    ++kept;
  }
  carved->indices.resize(static_cast<size_t>(3 * kept));
}

}  // namespace voxmocap
