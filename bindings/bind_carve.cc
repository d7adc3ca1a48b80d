// Voxel grids and carving.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/carve/heading.h"
#include "voxmocap/carve/carver.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

namespace {

// Checked views of the per-sensor images; `keep` holds the arrays for the call.
std::vector<SensorImages> ImagesOf(const Rig& rig, const py::list& depths, const py::list& labels,
                                   std::vector<py::array>* keep) {
  if (depths.size() != rig.sensors.size() || labels.size() != rig.sensors.size()) {
    throw py::value_error("carve: need one depth image and one label image per sensor (" +
                          std::to_string(rig.sensors.size()) + "), got " + std::to_string(depths.size()) +
                          " and " + std::to_string(labels.size()));
  }
  std::vector<SensorImages> images;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    const auto& k = rig.sensors[s].intrinsics;
    auto d = RequireArray<uint16_t>(depths[s], "depths[" + std::to_string(s) + "]", {k.height, k.width});
    auto l = RequireArray<uint8_t>(labels[s], "labels[" + std::to_string(s) + "]", {k.height, k.width});
    images.push_back({{d.data(), k.width, k.height}, {l.data(), k.width, k.height}});
    keep->push_back(d);
    keep->push_back(l);
  }
  return images;
}

}  // namespace

void BindCarve(py::module_& m) {
  py::class_<GridSpec>(m, "GridSpec", "A world-aligned voxel grid: origin (corner), size in voxels, voxel size.")
      .def(py::init([](const Eigen::Vector3d& origin_m, const Eigen::Vector3i& size_vox, double voxel_size_m) {
             GridSpec g{origin_m, size_vox, voxel_size_m};
             g.Validate();
             return g;
           }),
           "origin_m"_a, "size_vox"_a, "voxel_size_m"_a = 0.01)
      .def_readonly("origin_m", &GridSpec::origin_m)
      .def_readonly("size_vox", &GridSpec::size_vox)
      .def_readonly("voxel_size_m", &GridSpec::voxel_size_m)
      .def_property_readonly("num_voxels", &GridSpec::NumVoxels)
      .def("__repr__", [](const GridSpec& g) {
        return "GridSpec(" + std::to_string(g.size_vox.x()) + "x" + std::to_string(g.size_vox.y()) + "x" +
               std::to_string(g.size_vox.z()) + " at " + std::to_string(g.voxel_size_m) + " m)";
      });

  m.def(
      "grid_around_points",
      [](const py::object& points, double voxel_size_m, double padding_m) {
        auto p = RequireArray<float>(points, "points", {-1, 3});
        std::vector<Eigen::Vector3f> v(p.shape(0));
        for (py::ssize_t i = 0; i < p.shape(0); ++i) v[i] = Eigen::Map<const Eigen::Vector3f>(p.data() + 3 * i);
        return GridAroundPoints(v, voxel_size_m, padding_m);
      },
      "points"_a, "voxel_size_m"_a = 0.01, "padding_m"_a = 0.05,
      "The lattice-aligned grid covering world points (N, 3) float32 plus padding.");

  py::enum_<CarvePolicy>(m, "CarvePolicy", "What a sensor says of a voxel it cannot test.")
      .value("KEEP", CarvePolicy::kKeep)
      .value("CARVE", CarvePolicy::kCarve);

  py::class_<CarveConfig>(m, "CarveConfig", "Carving tolerances and the policies for untestable voxels.")
      .def(py::init<>())
      .def_readwrite("outside_image", &CarveConfig::outside_image)
      .def_readwrite("no_reading", &CarveConfig::no_reading)
      .def_readwrite("occluded", &CarveConfig::occluded)
      .def_readwrite("behind_scene", &CarveConfig::behind_scene)
      .def_readwrite("behind_scene_min_views", &CarveConfig::behind_scene_min_views)
      .def_readwrite("floor_z_m", &CarveConfig::floor_z_m)
      .def_readwrite("max_behind_surface_m", &CarveConfig::max_behind_surface_m,
                     "carve_persons keeps a voxel only where some sensor measures a surface at most this far in "
                     "front of it (the volume hidden behind every view goes); 0: off.")
      .def_readwrite("free_space_tolerance_m", &CarveConfig::free_space_tolerance_m)
      .def_readwrite("free_space_tolerance_per_m2", &CarveConfig::free_space_tolerance_per_m2)
      .def_readwrite("num_threads", &CarveConfig::num_threads)
      .def("validate", &CarveConfig::Validate);

  py::class_<CarveResult>(m, "CarveResult", "The carved grid of one person.")
      .def_readonly("grid", &CarveResult::grid)
      .def_property_readonly("num_occupied", &CarveResult::NumOccupied)
      .def_property_readonly(
          "occupancy",
          [](py::object self) {
            const CarveResult& r = self.cast<const CarveResult&>();
            const auto& n = r.grid.size_vox;
            return ReadOnlyView(r.occupancy.data(), {n.x(), n.y(), n.z()}, self);
          },
          "Read-only view (nx, ny, nz) uint8, 1 = occupied; no copy.")
      .def_property_readonly(
          "indices",
          [](py::object self) {
            const CarveResult& r = self.cast<const CarveResult&>();
            return ReadOnlyView(r.indices.data(), {static_cast<py::ssize_t>(r.NumOccupied()), 3}, self);
          },
          "Read-only view (N, 3) int32 of the occupied voxels (ix, iy, iz), in linear order; no copy.")
      .def_property_readonly(
          "centres_m",
          [](const CarveResult& r) {
            return ArrayFromVector(OccupiedCentres(r), {static_cast<py::ssize_t>(r.NumOccupied()), 3});
          },
          "World centres (N, 3) float32 of the occupied voxels (new array).");

  m.def(
      "carve",
      [](const Rig& rig, const py::list& depths, const py::list& labels, int person, const GridSpec& grid,
         const CarveConfig& config, bool reference) {
        std::vector<py::array> keep;
        const auto images = ImagesOf(rig, depths, labels, &keep);
        py::gil_scoped_release release;
        return reference ? CarveReference(rig, images, person, grid, config) : Carve(rig, images, person, grid, config);
      },
      "rig"_a, "depths"_a, "labels"_a, "person"_a, "grid"_a, "config"_a = CarveConfig{}, "reference"_a = false,
      "Carves `grid` for label `person` from per-sensor (H, W) uint16 depths and uint8 labels "
      "(views, not copied). reference=True runs the slow reference carver.");

  m.def(
      "estimate_heading",
      [](const CarveResult& carved) {
        const Heading h = EstimateHeading(carved);
        return py::make_tuple(h.yaw_rad, Eigen::Vector2d(h.pivot_m));
      },
      "carved"_a, "(yaw_rad, pivot_m (2,)): the principal horizontal axis of the shoulder band (mod pi).");
  m.def("position_reference", [](const CarveResult& carved) { return Eigen::Vector3i(PositionReference(carved)); },
        "carved"_a,
        "(ix, iy, iz) int: the voxel that the forest's position tests measure from: the occupied voxels' "
        "centroid across, the floor (world z = 0) up.");
  m.def(
      "turn_to_heading",
      [](const CarveResult& carved, double yaw_rad, const Eigen::Vector2d& pivot_m) {
        py::gil_scoped_release release;
        return TurnToHeading(carved, Heading{yaw_rad, pivot_m});
      },
      "carved"_a, "yaw_rad"_a, "pivot_m"_a,
      "The carved person turned by -yaw about the vertical through pivot, resampled into a new grid.");

  m.def(
      "pivot_on_half_voxels",
      [](const Eigen::Vector2d& pivot_m, double voxel_size_m) { return Eigen::Vector2d(PivotOnHalfVoxels(pivot_m, voxel_size_m)); },
      "pivot_m"_a, "voxel_size_m"_a,
      "The pivot (2,) moved to the nearest multiple of half a voxel in x and y: about it, half_turn is exact.");
  m.def(
      "half_turn",
      [](const CarveResult& turned, const Eigen::Vector2d& pivot_m) {
        py::gil_scoped_release release;
        return HalfTurn(turned, pivot_m);
      },
      "turned"_a, "pivot_m"_a,
      "A carving turned about pivot (on the half-voxel lattice) turned half a circle more about it, by "
      "mirroring its columns: turn_to_heading with yaw + pi, without resampling.");

  m.def(
      "carve_persons",
      [](const Rig& rig, const py::list& depths, const py::list& labels, int num_persons, double voxel_size_m,
         double padding_m, const CarveConfig& config) {
        std::vector<py::array> keep;
        const auto images = ImagesOf(rig, depths, labels, &keep);
        py::gil_scoped_release release;
        return CarvePersons(rig, images, num_persons, voxel_size_m, padding_m, config);
      },
      "rig"_a, "depths"_a, "labels"_a, "num_persons"_a, "voxel_size_m"_a = 0.01, "padding_m"_a = 0.0,
      "config"_a = CarveConfig{}, "One grid per person 1..num_persons, around its fused points, carved.");
}

}  // namespace voxmocap::bindings
