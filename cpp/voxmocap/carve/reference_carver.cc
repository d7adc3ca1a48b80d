// The reference carver: every voxel, every sensor, the full projection model. Slow and
// plain on purpose; the fast carver must agree with it exactly.
#include "voxmocap/carve/carver.h"

namespace voxmocap {

CarveResult CarveReference(const Rig& rig, const std::vector<SensorImages>& images, int person,
                           const GridSpec& grid, const CarveConfig& config) {
  carve_detail::CheckInputs(rig, images, person, grid, config);
  CarveResult result;
  result.grid = grid;
  result.occupancy.assign(grid.NumVoxels(), 0);
  const int first_z = carve_detail::FirstLayerAboveFloor(config, grid);
  for (int ix = 0; ix < grid.size_vox.x(); ++ix) {
    for (int iy = 0; iy < grid.size_vox.y(); ++iy) {
      for (int iz = first_z; iz < grid.size_vox.z(); ++iz) {
        unsigned votes = 0;
        for (size_t s = 0; s < rig.sensors.size(); ++s) {
          const Sensor& sensor = rig.sensors[s];
          const carve_detail::VoxelToCamera to_camera(sensor.CameraFromWorld().topRows<3>(), grid);
          const Eigen::Vector3d p = to_camera.At(ix, iy, iz);
          int col = 0, row = 0;
          const bool visible = p.z() > 0 && [&] {
            const Eigen::Vector2d uv = sensor.intrinsics.Project(p);
            return PixelOf(sensor.intrinsics, uv.x(), uv.y(), &col, &row);
          }();
          if (!visible) {
            if (config.outside_image == CarvePolicy::kCarve) carve_detail::AddVote(&votes, carve_detail::PixelVote::kCarves);
          } else {
            carve_detail::AddVote(&votes, carve_detail::PixelVoteOf(config, images[s], person, p.z(), col, row));
          }
        }
        if (!carve_detail::VoxelCarved(config, votes)) {
          result.occupancy[grid.Linear(ix, iy, iz)] = 1;
          result.indices.insert(result.indices.end(), {ix, iy, iz});
        }
      }
    }
  }
  return result;
}

}  // namespace voxmocap
