// Analytic scenes (planes, spheres, boxes, cylinders) rendered into a sensor.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/render/analytic_scene.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

void BindRender(py::module_& m) {
  py::class_<Solid>(m, "Solid", "An analytic solid with an object id (1..255).")
      .def_static("plane", &Solid::Plane, "point"_a, "normal"_a, "object_id"_a)
      .def_static("sphere", &Solid::Sphere, "centre"_a, "radius"_a, "object_id"_a)
      .def_static("box", &Solid::Box, "centre"_a, "half_extents"_a,
                  "world_from_box"_a = Eigen::Matrix3d::Identity(), "object_id"_a = 1)
      .def_static("cylinder", &Solid::Cylinder, "start"_a, "end"_a, "radius"_a, "object_id"_a)
      .def_readonly("object_id", &Solid::object_id)
      .def("volume", &Solid::Volume)
      .def(
          "contains",
          [](const Solid& s, const py::object& points) {
            auto p = RequireArray<double>(points, "points", {-1, 3});
            const auto r = p.unchecked<2>();
            std::vector<uint8_t> inside(r.shape(0));
            for (py::ssize_t i = 0; i < r.shape(0); ++i) inside[i] = s.Contains({r(i, 0), r(i, 1), r(i, 2)});
            return ArrayFromVector(std::move(inside), {r.shape(0)}).attr("astype")("bool");
          },
          "points"_a, "Whether each world point (N, 3) float64 lies inside (N,) bool.");

  py::class_<AnalyticScene>(m, "AnalyticScene", "A scene of analytic solids, ray cast into depth images.")
      .def(py::init([](std::vector<Solid> solids) { return AnalyticScene{std::move(solids)}; }), "solids"_a)
      .def_readonly("solids", &AnalyticScene::solids)
      .def(
          "render",
          [](const AnalyticScene& scene, const Sensor& sensor, double max_range_m) {
            std::vector<uint16_t> depth;
            std::vector<uint8_t> ids;
            {
              py::gil_scoped_release release;
              scene.Render(sensor, max_range_m, &depth, &ids);
            }
            const py::ssize_t h = sensor.intrinsics.height, w = sensor.intrinsics.width;
            return py::make_tuple(ArrayFromVector(std::move(depth), {h, w}), ArrayFromVector(std::move(ids), {h, w}));
          },
          "sensor"_a, "max_range_m"_a = 10.0,
          "(depth_mm (H, W) uint16, object_ids (H, W) uint8), new arrays: exact depth along the "
          "optical axis rounded to mm, 0 where nothing is hit.");
}

}  // namespace voxmocap::bindings
