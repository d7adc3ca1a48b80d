// Analytic scenes (planes, spheres, boxes, cylinders) rendered into a sensor.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/render/analytic_scene.h"
#include "voxmocap/render/mesh_renderer.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

namespace {

// Checked views of [(vertices_m, faces, face_parts | None, object_id)]; `keep` holds the arrays.
std::vector<MeshView> MeshViewsOf(const py::list& meshes, std::vector<py::array>* keep) {
  std::vector<MeshView> views;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const std::string name = "meshes[" + std::to_string(i) + "]";
    if (!py::isinstance<py::tuple>(meshes[i]) || py::len(meshes[i]) != 4) {
      throw py::value_error(name + ": expected a tuple (vertices_m, faces, face_parts, object_id)");
    }
    const py::tuple mesh = meshes[i].cast<py::tuple>();
    auto v = RequireArray<float>(mesh[0], name + ".vertices_m", {-1, 3});
    auto f = RequireArray<int32_t>(mesh[1], name + ".faces", {-1, 3});
    MeshView view{v.data(), static_cast<int>(v.shape(0)), f.data(), static_cast<int>(f.shape(0)), nullptr,
                  mesh[3].cast<uint8_t>()};
    if (!mesh[2].is_none()) {
      auto parts = RequireArray<uint8_t>(mesh[2], name + ".face_parts", {f.shape(0)});
      view.face_parts = parts.data();
      keep->push_back(parts);
    }
    keep->push_back(v);
    keep->push_back(f);
    views.push_back(view);
  }
  return views;
}

py::tuple ImagesToTuple(RenderedImages&& r) {
  const py::ssize_t h = r.height, w = r.width;
  return py::make_tuple(ArrayFromVector(std::move(r.depth_mm), {h, w}), ArrayFromVector(std::move(r.parts), {h, w}),
                        ArrayFromVector(std::move(r.object_ids), {h, w}));
}

}  // namespace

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

  m.def(
      "render_meshes",
      [](const Sensor& sensor, const py::list& meshes, const py::object& background_depth_mm,
         const py::object& background_ids, double max_range_m) {
        const auto& k = sensor.intrinsics;
        std::vector<py::array> keep;
        const std::vector<MeshView> views = MeshViewsOf(meshes, &keep);
        const uint16_t* bg_depth = nullptr;
        const uint8_t* bg_ids = nullptr;
        if (!background_depth_mm.is_none()) {
          auto a = RequireArray<uint16_t>(background_depth_mm, "background_depth_mm", {k.height, k.width});
          bg_depth = a.data();
          keep.push_back(a);
        }
        if (!background_ids.is_none()) {
          auto a = RequireArray<uint8_t>(background_ids, "background_ids", {k.height, k.width});
          bg_ids = a.data();
          keep.push_back(a);
        }
        RenderedImages r;
        {
          py::gil_scoped_release release;
          r = RenderMeshes(sensor, views, bg_depth, bg_ids, max_range_m);
        }
        return ImagesToTuple(std::move(r));
      },
      "sensor"_a, "meshes"_a, "background_depth_mm"_a = py::none(), "background_ids"_a = py::none(),
      "max_range_m"_a = 10.0,
      "Z-buffer render of meshes [(vertices_m (V, 3) float32, faces (F, 3) int32, face_parts (F,) uint8 "
      "or None, object_id)] over an optional static background. Returns new arrays "
      "(depth_mm uint16, parts uint8, object_ids uint8), each (H, W).");

  m.def(
      "render_meshes_rig",
      [](const Rig& rig, const py::list& meshes, const py::list& backgrounds) {
        if (backgrounds.size() != rig.sensors.size()) {
          throw py::value_error("render_meshes_rig: need one (depth_mm, object_ids) background per sensor");
        }
        std::vector<py::array> keep;
        const std::vector<MeshView> views = MeshViewsOf(meshes, &keep);
        std::vector<const uint16_t*> bg_depth;
        std::vector<const uint8_t*> bg_ids;
        for (size_t s = 0; s < rig.sensors.size(); ++s) {
          const auto& k = rig.sensors[s].intrinsics;
          const py::tuple bg = backgrounds[s].cast<py::tuple>();
          const std::string name = "backgrounds[" + std::to_string(s) + "]";
          if (bg.size() != 2) throw py::value_error(name + ": expected (depth_mm, object_ids)");
          auto d = RequireArray<uint16_t>(bg[0], name + ".depth_mm", {k.height, k.width});
          auto i = RequireArray<uint8_t>(bg[1], name + ".object_ids", {k.height, k.width});
          bg_depth.push_back(d.data());
          bg_ids.push_back(i.data());
          keep.push_back(d);
          keep.push_back(i);
        }
        std::vector<RenderedImages> images;
        {
          py::gil_scoped_release release;
          images = RenderMeshesRig(rig, views, bg_depth, bg_ids);
        }
        py::list out;
        for (auto& r : images) out.append(ImagesToTuple(std::move(r)));
        return out;
      },
      "rig"_a, "meshes"_a, "backgrounds"_a,
      "render_meshes for every sensor, the sensors shared between the cores: a list of "
      "(depth_mm, parts, object_ids) per sensor.");
}
}  // namespace voxmocap::bindings
