// Joints by mean shift.
#include <pybind11/stl.h>

#include <cmath>
#include <numeric>
#include <optional>

#include "bindings.h"
#include "voxmocap/core/check.h"
#include "voxmocap/joints/leg_continuity.h"
#include "voxmocap/joints/limb_repair.h"
#include "voxmocap/joints/mean_shift.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

namespace {
// A (13, 3) array of joint positions as SkeletonJoints: a joint is found where it is finite.
SkeletonJoints JointsOfArray(const py::handle& obj, const std::string& name) {
  auto a = RequireArray<double>(obj, name, {kNumJoints, 3});
  SkeletonJoints joints;
  for (int j = 0; j < kNumJoints; ++j) {
    joints[j].position_m = Eigen::Vector3d(a.at(j, 0), a.at(j, 1), a.at(j, 2));
    joints[j].found = joints[j].position_m.allFinite();
  }
  return joints;
}

py::dict EstimateToDict(const JointEstimate& e) {
  py::dict d;
  d["position_m"] = py::make_tuple(e.position_m.x(), e.position_m.y(), e.position_m.z());
  d["found"] = e.found;
  d["support"] = e.support;
  d["confidence"] = e.confidence;
  d["radius_m"] = e.radius_m;
  return d;
}
}  // namespace

void BindJoints(py::module_& m) {
  py::class_<MeanShiftConfig>(m, "MeanShiftConfig", "The shrinking-window mean shift of the joints.")
      .def(py::init<>())
      .def_readwrite("start_radius_m", &MeanShiftConfig::start_radius_m)
      .def_readwrite("target_radius_m", &MeanShiftConfig::target_radius_m)
      .def_readwrite("shrink", &MeanShiftConfig::shrink)
      .def_readwrite("min_density_ratio", &MeanShiftConfig::min_density_ratio)
      .def_readwrite("max_iterations", &MeanShiftConfig::max_iterations)
      .def_readwrite("tolerance_m", &MeanShiftConfig::tolerance_m)
      .def_readwrite("min_weight", &MeanShiftConfig::min_weight)
      .def_readwrite("min_support", &MeanShiftConfig::min_support)
      .def_readwrite("coarse_cell_m", &MeanShiftConfig::coarse_cell_m,
                     "windows at least coarse_min_radius_m wide shift over cells pooled into cubes of this (0: never)")
      .def_readwrite("coarse_min_radius_m", &MeanShiftConfig::coarse_min_radius_m)
      .def("validate", &MeanShiftConfig::Validate);

  py::class_<LimbRepairConfig>(m, "LimbRepairConfig",
                             "The repairs of limb joints after mean shift: knees and feet put on one limb, arm joints out of "
                             "reach of the joint above, wrists drawn to their elbows (joints/limb_repair.h).")
      .def(py::init<>())
      .def_readwrite("enabled", &LimbRepairConfig::enabled)
      .def_readwrite("min_separation_m", &LimbRepairConfig::min_separation_m)
      .def_readwrite("suppression_radius_m", &LimbRepairConfig::suppression_radius_m)
      .def_readwrite("min_second_share", &LimbRepairConfig::min_second_share)
      .def_readwrite("feet_follow_knees", &LimbRepairConfig::feet_follow_knees)
      .def_readwrite("elbow_reach_m", &LimbRepairConfig::elbow_reach_m,
                     "an elbow is sought among its cells within this of its shoulder (0: off)")
      .def_readwrite("wrist_reach_m", &LimbRepairConfig::wrist_reach_m,
                     "a wrist is sought among its cells within this of its elbow (0: off)")
      .def_readwrite("min_forearm_m", &LimbRepairConfig::min_forearm_m,
                     "a wrist closer than this to its elbow is moved to the forearm's far end (0: off)")
      .def_readwrite("forearm_end_min_weight", &LimbRepairConfig::forearm_end_min_weight,
                     "the forearm's end is sought among cells of at least this wrist weight")
      .def_readwrite("forearm_end_quantile", &LimbRepairConfig::forearm_end_quantile,
                     "... as far from the elbow as this quantile of their distances (by voxels)")
      .def("validate", &LimbRepairConfig::Validate);

  py::class_<LegContinuityConfig>(m, "LegContinuityConfig",
                                  "Legs traded back to follow the frame set before (joints/leg_continuity.h).")
      .def(py::init<>())
      .def_readwrite("swap_ratio", &LegContinuityConfig::swap_ratio,
                     "traded when the traded knees and feet lie under this share of the labelled ones' distance "
                     "from the earlier ones (0: never)")
      .def_readwrite("match_radius_m", &LegContinuityConfig::match_radius_m,
                     "a person's earlier skeleton: the one whose hips' midpoint lies nearest, within this")
      .def("validate", &LegContinuityConfig::Validate);

  m.def(
      "follow_earlier_legs",
      [](const py::list& earlier, const py::list& now, const LegContinuityConfig& config) {
        std::vector<SkeletonJoints> before, current;
        for (size_t i = 0; i < earlier.size(); ++i) {
          before.push_back(JointsOfArray(earlier[i], "earlier[" + std::to_string(i) + "]"));
        }
        for (size_t i = 0; i < now.size(); ++i) {
          current.push_back(JointsOfArray(now[i], "now[" + std::to_string(i) + "]"));
        }
        std::vector<SkeletonJoints*> pointers;
        for (SkeletonJoints& j : current) pointers.push_back(&j);
        return FollowEarlierLegs(before, &pointers, config);
      },
      "earlier"_a, "now"_a, "config"_a = LegContinuityConfig{},
      "Which of the skeletons `now` (a list of (13, 3) joint positions, NaN where not found) are to have their knees "
      "and feet traded to follow the frame set before (`earlier`, the same), as live capture trades them. A list of "
      "bools; the arrays are not changed.");

  m.def(
      "mean_shift_mode",
      [](const py::object& points, const py::object& weights, const MeanShiftConfig& config, bool reference) {
        auto p = RequireArray<float>(points, "points_m", {-1, 3});
        auto w = RequireArray<float>(weights, "weights", {p.shape(0)});
        JointEstimate e;
        {
          py::gil_scoped_release release;
          e = reference ? MeanShiftModeReference(p.data(), w.data(), p.shape(0), config)
                        : MeanShiftMode(p.data(), w.data(), p.shape(0), config);
        }
        return EstimateToDict(e);
      },
      "points_m"_a, "weights"_a, "config"_a = MeanShiftConfig{}, "reference"_a = false,
      "The mode of weighted points (N, 3) float32 with weights (N,) float32, as a dict.");

  m.def(
      "estimate_joints",
      [](const py::object& points, const py::object& posteriors, const MeanShiftConfig& config,
         const std::optional<LimbRepairConfig>& limb_repair, const py::object& cell_voxels) {
        const int64_t n = py::isinstance<py::array>(points) ? py::reinterpret_borrow<py::array>(points).shape(0) : 0;
        std::array<JointEstimate, kNumJoints> joints;
        if (n == 0) {
          // Nobody in view: no cells, no skeleton, and no error.
          RequireArray<float>(posteriors, "posteriors", {-1, kNumParts}).shape(0);
        } else {
          auto p = RequireArray<float>(points, "points_m", {-1, 3});
          auto q = RequireArray<float>(posteriors, "posteriors", {p.shape(0), kNumParts});
          std::optional<py::array_t<float, py::array::c_style>> v;
          if (!cell_voxels.is_none()) v = RequireArray<float>(cell_voxels, "cell_voxels", {p.shape(0)});
          const float* voxels = v ? v->data() : nullptr;
          for (py::ssize_t i = 0; voxels && i < p.shape(0); ++i) {
            VOXMOCAP_CHECK(std::isfinite(voxels[i]) && voxels[i] > 0,
                           "estimate_joints: cell_voxels[" << i << "] must be a count > 0, got " << voxels[i]);
          }
          py::gil_scoped_release release;
          // As the one-call pipeline does: the repairs reuse the joints' cells.
          std::vector<int> parts(kNumParts);
          std::iota(parts.begin(), parts.end(), 0);
          JointCells cells;
          joints = EstimateJointsFromParts(p.data(), q.data(), p.shape(0), parts, config, &cells, voxels);
          if (limb_repair) {
            RepairLimbJoints(p.data(), q.data(), p.shape(0), parts, config, *limb_repair, &joints, &cells, voxels);
          }
        }
        std::vector<double> pos(kNumJoints * 3), support(kNumJoints), confidence(kNumJoints);
        std::vector<uint8_t> found(kNumJoints);
        for (int j = 0; j < kNumJoints; ++j) {
          for (int a = 0; a < 3; ++a) pos[3 * j + a] = joints[j].position_m[a];
          found[j] = joints[j].found;
          support[j] = joints[j].support;
          confidence[j] = joints[j].confidence;
        }
        py::dict out;
        out["positions_m"] = ArrayFromVector(std::move(pos), {kNumJoints, 3});
        out["found"] = ArrayFromVector(std::move(found), {kNumJoints}).attr("astype")("bool");
        out["support"] = ArrayFromVector(std::move(support), {kNumJoints});
        out["confidence"] = ArrayFromVector(std::move(confidence), {kNumJoints});
        return out;
      },
      "points_m"_a, "posteriors"_a, "config"_a = MeanShiftConfig{}, "limb_repair"_a = py::none(),
      "cell_voxels"_a = py::none(),
      "The 13 joints from cells (N, 3) float32 with part posteriors (N, NUM_PARTS) float32: a dict of "
      "positions_m (13, 3) (NaN = missing), found, support and confidence (13,). An empty cell set gives "
      "no joints and no error. With limb_repair (a LimbRepairConfig), knees, feet, elbows and wrists are then repaired as the "
      "one-call pipeline does. cell_voxels (N,) float32: the voxels each cell stands for (block_cells), its "
      "weight the posteriors' times that; None: one voxel a cell.");
}

}  // namespace voxmocap::bindings
