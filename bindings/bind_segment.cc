// Background models and frame-set segmentation.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/segment/person_matching.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

namespace {
DepthView DepthViewOf(const py::array_t<uint16_t, py::array::c_style>& a) {
  return {a.data(), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0))};
}
}  // namespace

void BindSegment(py::module_& m) {
  py::class_<BackgroundModel>(m, "BackgroundModel", "Per-pixel median depth of the empty scene.")
      .def(py::init<int, int>(), "width"_a, "height"_a)
      .def(
          "add",
          [](BackgroundModel& b, const py::object& depth) {
            auto a = RequireArray<uint16_t>(depth, "depth_mm", {b.height(), b.width()});
            b.Add(DepthViewOf(a));
          },
          "depth_mm"_a, "Adds one (H, W) uint16 frame of the empty scene (copied).")
      .def("finalize", &BackgroundModel::Finalize, "min_valid_fraction"_a = 0.5,
           py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("num_frames", &BackgroundModel::num_frames)
      .def_property_readonly("finalized", &BackgroundModel::finalized)
      .def_property_readonly(
          "depth_mm",
          [](py::object self) {
            const BackgroundModel& b = self.cast<const BackgroundModel&>();
            if (!b.finalized()) throw py::value_error("BackgroundModel.depth_mm: call finalize() first");
            return ReadOnlyView(b.depth_mm().data(), {b.height(), b.width()}, self);
          },
          "Read-only view (H, W) uint16 of the background, 0 = unknown.");

  py::class_<SegmentConfig>(m, "SegmentConfig", "Parameters of foreground segmentation and person matching.")
      .def(py::init<>())
      .def_readwrite("margin_m", &SegmentConfig::margin_m)
      .def_readwrite("margin_per_m2", &SegmentConfig::margin_per_m2)
      .def_readwrite("volume_min_m", &SegmentConfig::volume_min_m)
      .def_readwrite("volume_max_m", &SegmentConfig::volume_max_m)
      .def_readwrite("open_radius_px", &SegmentConfig::open_radius_px)
      .def_readwrite("depth_jump_m", &SegmentConfig::depth_jump_m)
      .def_readwrite("depth_jump_per_m2", &SegmentConfig::depth_jump_per_m2)
      .def_readwrite("min_component_px", &SegmentConfig::min_component_px)
      .def_readwrite("match_radius_m", &SegmentConfig::match_radius_m)
      .def_readwrite("max_persons", &SegmentConfig::max_persons)
      .def_readwrite("no_surface_margin_px", &SegmentConfig::no_surface_margin_px)
      .def("validate", &SegmentConfig::Validate);

  py::class_<Person>(m, "Person", "A person found in a frame set.")
      .def_readonly("id", &Person::id)
      .def_readonly("centroid_m", &Person::centroid_m)
      .def_readonly("pixels_per_sensor", &Person::pixels_per_sensor)
      .def("__repr__", [](const Person& p) { return "Person(" + std::to_string(p.id) + ")"; });

  py::class_<Segmentation>(m, "Segmentation", "Per-sensor label images and the persons they label.")
      .def_readonly("persons", &Segmentation::persons)
      .def_property_readonly(
          "labels",
          [](py::object self) {
            const Segmentation& s = self.cast<const Segmentation&>();
            py::list out;
            for (size_t i = 0; i < s.labels.size(); ++i) {
              out.append(ReadOnlyView(s.labels[i].data(), {s.heights[i], s.widths[i]}, self));
            }
            return out;
          },
          "Per sensor, a read-only (H, W) uint8 view: 0 = background, k = person k, 255 = free space "
          "(no reading now nor in the empty scene, away from every person).");

  m.def(
      "segment_frame_set",
      [](const Rig& rig, const py::list& depths, const py::list& backgrounds, const SegmentConfig& config) {
        if (depths.size() != rig.sensors.size() || backgrounds.size() != rig.sensors.size()) {
          throw py::value_error("segment_frame_set: need one depth image and one background per sensor (" +
                                std::to_string(rig.sensors.size()) + ")");
        }
        std::vector<py::array_t<uint16_t, py::array::c_style>> keep;
        std::vector<DepthView> d, b;
        for (size_t s = 0; s < rig.sensors.size(); ++s) {
          const auto& k = rig.sensors[s].intrinsics;
          keep.push_back(RequireArray<uint16_t>(depths[s], "depths[" + std::to_string(s) + "]", {k.height, k.width}));
          d.push_back(DepthViewOf(keep.back()));
          keep.push_back(
              RequireArray<uint16_t>(backgrounds[s], "backgrounds[" + std::to_string(s) + "]", {k.height, k.width}));
          b.push_back(DepthViewOf(keep.back()));
        }
        py::gil_scoped_release release;
        return SegmentFrameSet(rig, d, b, config);
      },
      "rig"_a, "depths"_a, "backgrounds"_a, "config"_a = SegmentConfig{},
      "Segments one frame set: per sensor a (H, W) uint16 depth and background (views, not copied).");
}

}  // namespace voxmocap::bindings
