// Ground-truth voxel labels by propagation from the skeleton.
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/labels/propagative_labels.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

void BindLabels(py::module_& m) {
  m.def(
      "propagate_labels",
      [](const CarveResult& carved, const py::object& joints_m, double max_seed_distance_m) {
        auto j = RequireArray<double>(joints_m, "joints_m", {kNumJoints, 3});
        std::array<Eigen::Vector3d, kNumJoints> joints;
        for (int i = 0; i < kNumJoints; ++i) joints[i] = Eigen::Map<const Eigen::Vector3d>(j.data() + 3 * i);
        PropagationConfig config;
        config.max_seed_distance_m = max_seed_distance_m;
        PropagatedLabels labels;
        {
          py::gil_scoped_release release;
          labels = PropagateLabels(carved, joints, config);
        }
        const py::ssize_t n = static_cast<py::ssize_t>(labels.parts.size());
        return py::make_tuple(ArrayFromVector(std::move(labels.parts), {n}),
                              ArrayFromVector(std::move(labels.distance_m), {n}),
                              std::vector<int>(labels.seeds_per_part.begin(), labels.seeds_per_part.end()));
      },
      "carved"_a, "joints_m"_a, "max_seed_distance_m"_a = 0.06,
      "Propagative part labels of a carved person from its 13 joints ((13, 3) float64 world metres, "
      "NaN = missing): (parts (N,) uint8 in indices order, 0 = unreached; geodesic distance (N,) float32; "
      "seed voxels per part). New arrays.");
}

}  // namespace voxmocap::bindings
