// The pybind11 module voxmocap._core: one Bind<Module> per binding file.
#include <malloc.h>
#include <pybind11/pybind11.h>

#include "bindings.h"

PYBIND11_MODULE(_core, m) {
  // Every frame set allocates a few MB of results (voxel grids, images). Above glibc's
  // mmap threshold each of them would be fresh pages (page faults, zeroing, munmap), a
  // large share of a carve. Serve them from the heap instead, which reuses them.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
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
  voxmocap::bindings::BindPipeline(m);
  voxmocap::bindings::BindCalibrate(m);
#ifdef VOXMOCAP_WITH_CAPTURE
  voxmocap::bindings::BindCapture(m);
  voxmocap::bindings::BindLive(m);
#endif
}
