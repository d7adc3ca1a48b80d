// The pybind11 module voxmocap._core: one Bind<Module> per binding file.
#include <pybind11/pybind11.h>

#include "bindings.h"

PYBIND11_MODULE(_core, m) {
  m.doc() = "voxmocap engine: camera and rig types, analytic rendering, segmentation, carving.";
  voxmocap::bindings::BindCore(m);
  voxmocap::bindings::BindRender(m);
  voxmocap::bindings::BindSegment(m);
  voxmocap::bindings::BindCarve(m);
  voxmocap::bindings::BindSensorModel(m);
  voxmocap::bindings::BindForest(m);
  voxmocap::bindings::BindPixel(m);
  voxmocap::bindings::BindIo(m);
  voxmocap::bindings::BindLabels(m);
  voxmocap::bindings::BindJoints(m);
}
