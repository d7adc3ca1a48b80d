// Shared by the binding files: the Bind<Module> entry points and the checks that every
// numpy array passes at the border.
#pragma once

#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "voxmocap/core/depth_frame.h"
#include "voxmocap/core/rig.h"

namespace voxmocap::bindings {

namespace py = pybind11;

void BindCore(py::module_& m);
void BindRender(py::module_& m);
void BindSegment(py::module_& m);
void BindCarve(py::module_& m);
void BindSensorModel(py::module_& m);
void BindForest(py::module_& m);
void BindPixel(py::module_& m);
void BindIo(py::module_& m);
void BindLabels(py::module_& m);
void BindJoints(py::module_& m);
void BindPipeline(py::module_& m);
void BindCalibrate(py::module_& m);
void BindCapture(py::module_& m);  // built where OpenNI2 is (VOXMOCAP_WITH_CAPTURE)
void BindLive(py::module_& m);     // likewise

// Checks an array argument and returns it as array_t<T> without copying.
// Wrong type or dtype -> TypeError; wrong ndim or shape (-1 = any), non-contiguous or empty
// -> ValueError. Every message names the argument.
template <typename T>
py::array_t<T, py::array::c_style> RequireArray(const py::handle& obj, const std::string& name,
                                                std::initializer_list<py::ssize_t> shape) {
  if (!py::isinstance<py::array>(obj)) {
    throw py::type_error(name + ": expected a numpy array, got " +
                         std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  py::array a = py::reinterpret_borrow<py::array>(obj);
  // Compare the type number, not the dtype object: an array that crossed a pickle (a
  // worker process) carries an equal but distinct dtype. A byte-swapped array is refused.
  const py::dtype want = py::dtype::of<T>();
  const char order = a.dtype().byteorder();
  if (a.dtype().num() != want.num() || a.dtype().itemsize() != want.itemsize() || order == '>') {
    throw py::type_error(name + ": expected dtype " + std::string(py::str(py::dtype::of<T>())) + ", got " +
                         std::string(py::str(a.dtype())));
  }
  if (a.ndim() != static_cast<py::ssize_t>(shape.size())) {
    throw py::value_error(name + ": expected " + std::to_string(shape.size()) + " dimensions, got " +
                          std::to_string(a.ndim()));
  }
  int axis = 0;
  for (py::ssize_t want : shape) {
    if (want >= 0 && a.shape(axis) != want) {
      throw py::value_error(name + ": expected size " + std::to_string(want) + " on axis " + std::to_string(axis) +
                            ", got " + std::to_string(a.shape(axis)));
    }
    ++axis;
  }
  if (a.size() == 0) throw py::value_error(name + ": array is empty");
  if (!(a.flags() & py::array::c_style)) {
    throw py::value_error(name + ": array must be C-contiguous (use numpy.ascontiguousarray)");
  }
  return py::reinterpret_borrow<py::array_t<T, py::array::c_style>>(a);
}

// A read-only numpy view of memory owned by `owner` (kept alive by the array).
template <typename T>
py::array ReadOnlyView(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  py::array a(py::dtype::of<T>(), shape, {}, data, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

// Moves a vector into a new numpy array without copying its elements.
template <typename T>
py::array ArrayFromVector(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array(py::dtype::of<T>(), shape, {}, heap->data(), owner);
}

// One (H, W) uint16 depth image a sensor of the rig, each checked against its sensor's size;
// `arrays` keeps them alive while the views are in use. ValueError for a wrong count.
struct RigDepths {
  std::vector<py::array_t<uint16_t, py::array::c_style>> arrays;
  std::vector<DepthView> views;
};

inline RigDepths RigDepthsOf(const Rig& rig, const py::list& depths, const std::string& what) {
  if (depths.size() != rig.sensors.size()) {
    throw py::value_error(what + ": " + std::to_string(depths.size()) + " depth images for " +
                          std::to_string(rig.sensors.size()) + " sensors (need one depth image per sensor)");
  }
  RigDepths out;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    const auto& k = rig.sensors[s].intrinsics;
    out.arrays.push_back(RequireArray<uint16_t>(depths[s], "depths[" + std::to_string(s) + "]", {k.height, k.width}));
    out.views.push_back({out.arrays.back().data(), k.width, k.height});
  }
  return out;
}

}  // namespace voxmocap::bindings
