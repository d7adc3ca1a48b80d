// Core types: intrinsics, sensors, the rig, depth frames, the joint and part tables.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/core/body_model_tables.h"
#include "voxmocap/core/check.h"
#include "voxmocap/core/depth_frame.h"
#include "voxmocap/core/rig.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

void BindCore(py::module_& m) {
  py::class_<Intrinsics>(m, "Intrinsics", "Pinhole intrinsics with k1, k2, p1, p2, k3 distortion.")
      .def(py::init<>(), "The Xtion / Kinect v1 defaults at 640x480.")
      .def(py::init([](int width, int height, double fx, double fy, double cx, double cy,
                       std::array<double, 5> distortion) {
             Intrinsics k{width, height, fx, fy, cx, cy, distortion};
             k.Validate();
             return k;
           }),
           "width"_a, "height"_a, "fx"_a, "fy"_a, "cx"_a, "cy"_a,
           "distortion"_a = std::array<double, 5>{0, 0, 0, 0, 0})
      .def_static("xtion_default", &Intrinsics::XtionDefault)
      .def_readwrite("width", &Intrinsics::width)
      .def_readwrite("height", &Intrinsics::height)
      .def_readwrite("fx", &Intrinsics::fx)
      .def_readwrite("fy", &Intrinsics::fy)
      .def_readwrite("cx", &Intrinsics::cx)
      .def_readwrite("cy", &Intrinsics::cy)
      .def_readwrite("distortion", &Intrinsics::distortion)
      .def("validate", [](const Intrinsics& k) { k.Validate(); })
      .def("has_distortion", &Intrinsics::HasDistortion)
      .def(
          "project",
          [](const Intrinsics& k, const py::object& points) {
            auto p = RequireArray<double>(points, "points", {-1, 3});
            const auto r = p.unchecked<2>();
            std::vector<double> uv(2 * r.shape(0));
            for (py::ssize_t i = 0; i < r.shape(0); ++i) {
              VOXMOCAP_CHECK(r(i, 2) > 0, "project: points[" << i << "] has z <= 0");
              const Eigen::Vector2d q = k.Project({r(i, 0), r(i, 1), r(i, 2)});
              uv[2 * i] = q.x();
              uv[2 * i + 1] = q.y();
            }
            return ArrayFromVector(std::move(uv), {r.shape(0), 2});
          },
          "points_camera"_a, "Camera-frame points (N, 3) float64 -> pixel coordinates (N, 2) (new array).")
      .def("to_json", &Intrinsics::ToJson)
      .def_static("from_json", &Intrinsics::FromJson, "text"_a)
      .def("__eq__", &Intrinsics::operator==)
      .def("__repr__", [](const Intrinsics& k) {
        return "Intrinsics(" + std::to_string(k.width) + "x" + std::to_string(k.height) +
               ", fx=" + std::to_string(k.fx) + ", fy=" + std::to_string(k.fy) + ")";
      });

  py::class_<Sensor>(m, "Sensor", "One depth sensor: name, intrinsics, world_from_camera (4x4), time offset.")
      .def(py::init([](std::string name, Intrinsics intrinsics, const py::object& world_from_camera,
                       int64_t time_offset_us, std::string device) {
             auto a = RequireArray<double>(world_from_camera, "world_from_camera", {4, 4});
             Sensor s;
             s.name = std::move(name);
             s.intrinsics = intrinsics;
             s.time_offset_us = time_offset_us;
             s.device = std::move(device);
             s.world_from_camera = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(a.data());
             s.intrinsics.Validate("sensor '" + s.name + "'");
             CheckRigidTransform(s.world_from_camera, "sensor '" + s.name + "'.world_from_camera");
             return s;
           }),
           "name"_a, "intrinsics"_a, "world_from_camera"_a, "time_offset_us"_a = 0, "device"_a = "")
      .def_readonly("name", &Sensor::name)
      .def_readonly("intrinsics", &Sensor::intrinsics)
      .def_property_readonly("world_from_camera", [](const Sensor& s) { return Eigen::Matrix4d(s.world_from_camera); })
      .def_property_readonly("camera_from_world", &Sensor::CameraFromWorld)
      .def_property_readonly("centre_m", [](const Sensor& s) { return Eigen::Vector3d(s.CameraCentreWorld()); })
      .def_readonly("time_offset_us", &Sensor::time_offset_us)
      .def_readonly("device", &Sensor::device, "The device's serial or URI for live capture ('' = enumeration order).")
      .def(
          "has_in_view",
          [](const Sensor& s, const Eigen::Vector3d& world_m) { return s.HasInView(world_m); }, "world_m"_a,
          "Whether a world point (3,) lies in front of the sensor and on a pixel of its image.")
      .def("__repr__", [](const Sensor& s) { return "Sensor('" + s.name + "')"; });

  py::class_<Rig>(m, "Rig", "The sensor rig (rig.json).")
      .def(py::init([](std::vector<Sensor> sensors) {
             Rig r{std::move(sensors)};
             r.Validate();
             return r;
           }),
           "sensors"_a)
      .def_readonly("sensors", &Rig::sensors)
      .def("__len__", [](const Rig& r) { return r.sensors.size(); })
      .def("index_of", &Rig::IndexOf, "name"_a)
      .def(
          "sensors_with_in_view", [](const Rig& r, const Eigen::Vector3d& world_m) { return r.SensorsWithInView(world_m); },
          "world_m"_a, "How many sensors have a world point (3,) in front of them and on a pixel of their image.")
      .def("to_json", &Rig::ToJson)
      .def_static("from_json", &Rig::FromJson, "text"_a)
      .def_static("load", &Rig::Load, "path"_a)
      .def("save", &Rig::Save, "path"_a);

  py::class_<DepthFrame>(m, "DepthFrame", "One depth image (uint16 mm, 0 = no reading) with its sensor and time.")
      .def(py::init([](std::string sensor, int64_t timestamp_us, const py::object& depth_mm) {
             auto a = RequireArray<uint16_t>(depth_mm, "depth_mm", {-1, -1});
             DepthFrame f;
             f.sensor = std::move(sensor);
             f.timestamp_us = timestamp_us;
             f.height = static_cast<int>(a.shape(0));
             f.width = static_cast<int>(a.shape(1));
             f.depth_mm.assign(a.data(), a.data() + a.size());
             return f;
           }),
           "sensor"_a, "timestamp_us"_a, "depth_mm"_a, "Copies the pixels.")
      .def_readonly("sensor", &DepthFrame::sensor)
      .def_readonly("timestamp_us", &DepthFrame::timestamp_us)
      .def_property_readonly(
          "depth_mm",
          [](py::object self) {
            const DepthFrame& f = self.cast<const DepthFrame&>();
            return ReadOnlyView(f.depth_mm.data(), {f.height, f.width}, self);
          },
          "Read-only view (H, W) uint16 of the frame's pixels.")
      .def("to_json", &DepthFrame::ToJson)
      .def_static("from_json", &DepthFrame::FromJson, "text"_a);

  m.def(
      "back_project",
      [](const Sensor& sensor, const py::object& depth_mm, const py::object& labels, int label) {
        auto d = RequireArray<uint16_t>(depth_mm, "depth_mm", {-1, -1});
        DepthView dv{d.data(), static_cast<int>(d.shape(1)), static_cast<int>(d.shape(0))};
        std::vector<Eigen::Vector3f> points;
        if (labels.is_none()) {
          points = BackProject(sensor, dv);
        } else {
          auto l = RequireArray<uint8_t>(labels, "labels", {-1, -1});
          LabelView lv{l.data(), static_cast<int>(l.shape(1)), static_cast<int>(l.shape(0))};
          points = BackProject(sensor, dv, &lv, label);
        }
        std::vector<float> flat(3 * points.size());
        for (size_t i = 0; i < points.size(); ++i) {
          flat[3 * i] = points[i].x();
          flat[3 * i + 1] = points[i].y();
          flat[3 * i + 2] = points[i].z();
        }
        const py::ssize_t n = static_cast<py::ssize_t>(points.size());
        return ArrayFromVector(std::move(flat), {n, 3});
      },
      "sensor"_a, "depth_mm"_a, "labels"_a = py::none(), "label"_a = 0,
      "World points (N, 3) float32 of the valid pixels (only those whose label equals `label` "
      "when labels are given), row-major order. New array.");

  m.attr("JOINT_NAMES") = py::cast(std::vector<std::string>(kJointNames.begin(), kJointNames.end()));
  m.attr("NUM_PARTS") = kNumParts;
  m.attr("JOINT_PARENTS") = py::cast(std::vector<int>(kJointParent.begin(), kJointParent.end()));
  m.def("body_tables_json", &BodyTablesToJson, "The joint and body-part tables as JSON.");
}

}  // namespace voxmocap::bindings
