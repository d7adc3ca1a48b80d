// The offline pipeline in one call: frame set in, skeletons and stage timings out.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <string>

#include "bindings.h"
#include "voxmocap/forest/model_io.h"
#include "voxmocap/pipeline/model_settings.h"
#include "voxmocap/pipeline/skeleton_pipeline.h"
#include "voxmocap/pipeline/voxel_blocks.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

namespace {

std::vector<std::vector<uint16_t>> BackgroundsOf(const Rig& rig, const py::list& backgrounds) {
  if (backgrounds.size() != rig.sensors.size()) {
    throw py::value_error("SkeletonPipeline: need one background per sensor (" + std::to_string(rig.sensors.size()) +
                          "), got " + std::to_string(backgrounds.size()));
  }
  std::vector<std::vector<uint16_t>> out;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    const auto& k = rig.sensors[s].intrinsics;
    auto b = RequireArray<uint16_t>(backgrounds[s], "backgrounds[" + std::to_string(s) + "]", {k.height, k.width});
    out.emplace_back(b.data(), b.data() + b.size());
  }
  return out;
}

// The model from its file's bytes (ForestModel.to_bytes()), compiled for inference.
std::shared_ptr<const forest::VoxelForestPredictor> PredictorOf(const py::bytes& model) {
  const std::string data = model;
  py::gil_scoped_release release;
  const forest::Forest f = forest::DeserializeForest(reinterpret_cast<const uint8_t*>(data.data()), data.size());
  return std::make_shared<const forest::VoxelForestPredictor>(f);
}

py::dict TimingsDict(const StageTimings& t) {
  py::dict d;
  d["segment"] = t.segment_ms;
  d["carve"] = t.carve_ms;
  d["turn"] = t.turn_ms;
  d["classify"] = t.classify_ms;
  d["joints"] = t.joints_ms;
  d["total"] = t.total_ms;
  return d;
}

// One value a joint, (13,) new array.
template <typename T, typename F>
py::array JointArray(const PersonSkeleton& s, F value) {
  std::vector<T> v(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) v[j] = value(s.joints[j]);
  return ArrayFromVector(std::move(v), {kNumJoints});
}

}  // namespace

void BindPipeline(py::module_& m) {
  py::class_<PipelineConfig>(m, "PipelineConfig", "Everything the one-call pipeline runs with, but the model.")
      .def(py::init<>())
      .def_readwrite("segment", &PipelineConfig::segment)
      .def_readwrite("carve", &PipelineConfig::carve)
      .def_readwrite("voxel_size_m", &PipelineConfig::voxel_size_m)
      .def_readwrite("padding_m", &PipelineConfig::padding_m)
      .def_readwrite("mean_shift", &PipelineConfig::mean_shift)
      .def_readwrite("limb_repair", &PipelineConfig::limb_repair)
      .def_readwrite("leg_continuity", &PipelineConfig::leg_continuity,
                     "Legs traded back to follow the frame set before: applied by live capture and by "
                     "SkeletonTracker.process given the frame set before, not by process itself.")
      .def_readwrite("canonical_heading", &PipelineConfig::canonical_heading,
                     "Turn each person to its canonical heading before the forest (as the model was trained).")
      .def_property(
          "heading_sign",
          [](const PipelineConfig& c) { return c.heading_sign == PipelineConfig::HeadingSign::kForest ? "forest" : "feet"; },
          [](PipelineConfig& c, const std::string& v) {
            if (v == "forest") {
              c.heading_sign = PipelineConfig::HeadingSign::kForest;
            } else if (v == "feet") {
              c.heading_sign = PipelineConfig::HeadingSign::kFeet;
            } else {
              throw py::value_error("heading_sign: expected 'feet' or 'forest', got '" + v + "'");
            }
          },
          "How the half turn of the shoulder axis is decided: 'feet' or 'forest' (see heading.py).")
      .def_readwrite("sign_sample_every", &PipelineConfig::sign_sample_every)
      .def_readwrite("refine_heading", &PipelineConfig::refine_heading)
      .def_readwrite("refine_heading_passes", &PipelineConfig::refine_heading_passes)
      .def_readwrite("refine_heading_stop_deg", &PipelineConfig::refine_heading_stop_deg)
      .def_readwrite("heading_trees", &PipelineConfig::heading_trees)
      .def_readwrite("heading_axes", &PipelineConfig::heading_axes,
                     "Deciding afresh: how many axes, spread over a half turn from the shoulder band's, the forest "
                     "scores (each with both half turns) before the refinement; 1: the band's axis alone.")
      .def_readwrite("heading_axes_sample_every", &PipelineConfig::heading_axes_sample_every,
                     "With heading_axes > 1: each axis candidate is scored on every n-th voxel.")
      .def_readwrite("heading_axes_followed", &PipelineConfig::heading_axes_followed,
                     "Following an earlier heading: how many axes the forest scores, the earlier heading's (both half "
                     "turns) and the others spread over a half turn from it (each on its half turn nearer the earlier "
                     "heading); 1: the earlier axis alone.")
      .def_readwrite("heading_switch_margin", &PipelineConfig::heading_switch_margin,
                     "Following an earlier heading: how much higher (sign score) another axis must score than the "
                     "earlier axis to be taken instead.")
      .def_readwrite("heading_switch_margin_per_deg", &PipelineConfig::heading_switch_margin_per_deg,
                     "Following an earlier heading: the margin added a degree beyond 45 that another axis's turn lies "
                     "from the earlier heading.")
      .def_readwrite("heading_evidence_keep", &PipelineConfig::heading_evidence_keep,
                     "With earlier headings: the share of a person's earlier evidence for its half turn that the "
                     "next frame set adds to its own (0: each frame set's half turn is its own).")
      .def_readwrite("heading_axis_from_earlier", &PipelineConfig::heading_axis_from_earlier,
                     "With earlier headings: the first axis scored is the earlier heading's, not the shoulder "
                     "band's.")
      .def_readwrite("heading_follow_radius_m", &PipelineConfig::heading_follow_radius_m,
                     "How near (pivot to pivot, horizontal metres) an earlier heading must be to be the person's.")
      .def_property(
          "turned_joint_constant_m",
          [](const PipelineConfig& c) {
            return ArrayFromVector(std::vector<double>(c.turned_joint_constant_m.begin(), c.turned_joint_constant_m.end()),
                                   {kNumJoints, 3});
          },
          [](PipelineConfig& c, const py::object& value) {
            auto a = RequireArray<double>(value, "turned_joint_constant_m", {kNumJoints, 3});
            std::copy(a.data(), a.data() + 3 * kNumJoints, c.turned_joint_constant_m.begin());
          },
          "(13, 3) float64: each mode's constant correction in the turned frame (joint_corrections.py).")
      .def_property(
          "joint_pull_m",
          [](const PipelineConfig& c) {
            return ArrayFromVector(std::vector<double>(c.joint_pull_m.begin(), c.joint_pull_m.end()), {kNumJoints, 3, 3});
          },
          [](PipelineConfig& c, const py::object& value) {
            auto a = RequireArray<double>(value, "joint_pull_m", {kNumJoints, 3, 3});
            std::copy(a.data(), a.data() + 9 * kNumJoints, c.joint_pull_m.begin());
          },
          "(13, 3, 3) float64: each mode's pull towards its parent joint (a matrix times the unit direction, "
          "in metres; joint_corrections.py).")
      .def_property(
          "joint_child_pull_m",
          [](const PipelineConfig& c) {
            return ArrayFromVector(std::vector<double>(c.joint_child_pull_m.begin(), c.joint_child_pull_m.end()), {kNumJoints, 3, 3});
          },
          [](PipelineConfig& c, const py::object& value) {
            auto a = RequireArray<double>(value, "joint_child_pull_m", {kNumJoints, 3, 3});
            std::copy(a.data(), a.data() + 9 * kNumJoints, c.joint_child_pull_m.begin());
          },
          "(13, 3, 3) float64: each mode's pull towards its child joint (a matrix times the unit direction, "
          "in metres; joint_corrections.py).")
      .def_property(
          "confidence_calibration",
          [](const PipelineConfig& c) {
            py::dict out;
            for (int j = 0; j < kNumJoints; ++j) {
              if (c.confidence_calibration.confidence[j].empty()) continue;
              out[kJointNames[j]] = py::make_tuple(c.confidence_calibration.confidence[j],
                                                   c.confidence_calibration.probability[j]);
            }
            return out;
          },
          [](PipelineConfig& c, const py::dict& value) {
            ConfidenceCalibration calibration;
            for (auto item : value) {
              const std::string name = py::cast<std::string>(item.first);
              int joint = -1;
              for (int k = 0; k < kNumJoints; ++k) {
                if (name == kJointNames[k]) joint = k;
              }
              if (joint < 0) throw py::value_error("confidence_calibration: unknown joint '" + name + "'");
              auto knots = py::cast<std::pair<std::vector<double>, std::vector<double>>>(item.second);
              calibration.confidence[joint] = knots.first;
              calibration.probability[joint] = knots.second;
            }
            calibration.Validate();
            c.confidence_calibration = std::move(calibration);
          },
          "{joint name: (confidences, probabilities)}: the knots each joint's confidence is mapped through "
          "(tracking/confidence_calibration.py); {} leaves mean shift's share as it is.")
      .def_readwrite("min_person_voxels", &PipelineConfig::min_person_voxels,
                     "A person carved to fewer voxels is not reported (no skeleton, no heading to follow).")
      .def_readwrite("min_joint_views", &PipelineConfig::min_joint_views,
                     "A joint placed where fewer sensors than this, or than all but one of the rig's, have it in "
                     "view is not found; 0: off.")
      .def_readwrite("keep_voxels", &PipelineConfig::keep_voxels,
                     "Keep each person's grid and full posteriors (diagnostics).")
      .def_readwrite("num_threads", &PipelineConfig::num_threads, "The forest's threads; 0 = every core.")
      .def_readwrite("classify_block_vox", &PipelineConfig::classify_block_vox,
                     "(x, y, z) voxels of a block of which the forest classifies one (group_into_blocks); "
                     "(1, 1, 1): every voxel.")
      .def_readwrite("joints_from_blocks", &PipelineConfig::joints_from_blocks,
                     "With blocks, mean shift runs on them too (block_cells: a cell a block, weighing its voxels) "
                     "instead of on every voxel.")
      .def("validate", &PipelineConfig::Validate);

  py::class_<PersonSkeleton>(m, "PersonSkeleton", "One person's skeleton from the pipeline.")
      .def_readonly("person_id", &PersonSkeleton::person_id)
      .def_readonly("num_voxels", &PersonSkeleton::num_voxels)
      .def_property_readonly("joints_m",
                             [](const PersonSkeleton& s) {
                               std::vector<double> p(kNumJoints * 3);
                               for (int j = 0; j < kNumJoints; ++j) {
                                 for (int a = 0; a < 3; ++a) p[3 * j + a] = s.joints[j].position_m[a];
                               }
                               return ArrayFromVector(std::move(p), {kNumJoints, 3});
                             },
                             "(13, 3) world metres, NaN where missing (new array).")
      .def_property_readonly("found",
                             [](const PersonSkeleton& s) {
                               return JointArray<uint8_t>(s, [](const JointEstimate& j) { return j.found; })
                                   .attr("astype")("bool");
                             })
      .def_property_readonly("confidence", [](const PersonSkeleton& s) {
        return JointArray<double>(s, [](const JointEstimate& j) { return j.confidence; });
      })
      .def_property_readonly("support", [](const PersonSkeleton& s) {
        return JointArray<double>(s, [](const JointEstimate& j) { return j.support; });
      })
      .def_property_readonly("yaw_rad", [](const PersonSkeleton& s) { return s.heading.yaw_rad; })
      .def_property_readonly("pivot_m", [](const PersonSkeleton& s) { return Eigen::Vector2d(s.heading.pivot_m); })
      .def_property_readonly("heading_evidence", [](const PersonSkeleton& s) { return s.heading_evidence; },
                             "How much surer (sign score) the forest was of this half turn than of the other, with "
                             "the earlier frame sets' evidence it followed.")
      .def_property_readonly(
          "carved",
          [](py::object self) -> py::object {
            const PersonSkeleton& s = self.cast<const PersonSkeleton&>();
            if (!s.turned_carving) return py::none();
            return py::cast(&*s.turned_carving, py::return_value_policy::reference_internal, self);
          },
          "The grid the forest saw (keep_voxels only, else None); a view into this skeleton.")
      .def_property_readonly(
          "posteriors",
          [](py::object self) -> py::object {
            const PersonSkeleton& s = self.cast<const PersonSkeleton&>();
            if (!s.turned_carving) return py::none();
            return ReadOnlyView(s.posteriors.data(), {static_cast<py::ssize_t>(s.turned_carving->NumOccupied()), kNumParts}, self);
          },
          "Read-only view (N, NUM_PARTS) float32 of the carved voxels' posteriors (keep_voxels only, else None).");

  py::class_<PipelineResult>(m, "PipelineResult", "One frame set's skeletons and stage timings.")
      .def_property_readonly(
          "skeletons",
          [](py::object self) {
            const PipelineResult& r = self.cast<const PipelineResult&>();
            py::list out;
            for (const PersonSkeleton& s : r.skeletons) {
              out.append(py::cast(&s, py::return_value_policy::reference_internal, self));
            }
            return out;
          },
          "The people's skeletons, in the segmentation's order (views into this result, not copies).")
      .def(
          "headings",
          [](const PipelineResult& r) {
            py::list out;
            for (const EarlierHeading& e : HeadingsOf(r)) {
              out.append(py::make_tuple(e.heading.yaw_rad, Eigen::Vector2d(e.heading.pivot_m), e.evidence));
            }
            return out;
          },
          "Each person's heading and the evidence for its half turn, (yaw_rad, pivot_m, evidence): what "
          "SkeletonPipeline.process takes as `earlier` next.")
      .def_property_readonly("timings_ms", [](const PipelineResult& r) { return TimingsDict(r.timings); },
                             "Milliseconds of segment, carve, turn, classify, joints (summed over people) and total.");

  m.def(
      "group_into_blocks",
      [](const CarveResult& carved, const std::array<int, 3>& block_vox) {
        VoxelBlocks b;
        {
          py::gil_scoped_release release;
          b = GroupIntoBlocks(carved, block_vox);
        }
        const py::ssize_t m = b.NumBlocks(), n = static_cast<py::ssize_t>(b.block_of.size());
        return py::make_tuple(ArrayFromVector(std::move(b.representatives), {m, 3}),
                              ArrayFromVector(std::move(b.block_of), {n}));
      },
      "carved"_a, "block_vox"_a,
      "The blocks the pipeline classifies a carving by (pipeline/voxel_blocks.h): (representatives (M, 3) int32, "
      "block_of (N,) int32), the one voxel of each block the forest classifies and, for each occupied voxel, its "
      "block's row. ValueError for a side outside [1, 8].");

  m.def(
      "block_cells",
      [](const CarveResult& carved, const py::object& block_of) {
        auto of = RequireArray<int32_t>(block_of, "block_of", {carved.NumOccupied()});
        VoxelBlocks b;
        b.block_of.assign(of.data(), of.data() + of.shape(0));
        // Every block holds a voxel (group_into_blocks makes them from voxels): the blocks
        // are 0 .. the largest index.
        int32_t blocks = 0;
        for (int32_t k : b.block_of) blocks = std::max(blocks, k + 1);
        b.representatives.assign(static_cast<size_t>(3) * blocks, 0);
        std::vector<float> centres, voxels;
        {
          py::gil_scoped_release release;
          BlockCells(carved, b, &centres, &voxels);
        }
        const py::ssize_t m = static_cast<py::ssize_t>(voxels.size());
        return py::make_tuple(ArrayFromVector(std::move(centres), {m, 3}), ArrayFromVector(std::move(voxels), {m}));
      },
      "carved"_a, "block_of"_a,
      "The blocks of group_into_blocks (its block_of) as mean shift's cells, as the pipeline makes them "
      "(joints_from_blocks): (centres_m (M, 3) float32, the centroid of each block's voxels' centres; voxels (M,) "
      "float32, how many it holds), in the order of its representatives. ValueError for a block index below 0.");

  m.def(
      "follows_earlier",
      [](const py::object& previous_us, int64_t timestamp_us) {
        return FollowsEarlier(previous_us.is_none() ? -1 : previous_us.cast<int64_t>(), timestamp_us);
      },
      "previous_us"_a, "timestamp_us"_a,
      "Whether a frame set at timestamp_us follows the headings of one processed at previous_us (None: none yet): "
      "only when at most FOLLOW_MAX_GAP_US after it. Live capture's rule, for the offline paths.");
  m.attr("FOLLOW_MAX_GAP_US") = kFollowMaxGapUs;

  m.def(
      "pipeline_config_of_model",
      [](const py::bytes& model, const PipelineConfig& base) {
        const std::string data = model;
        py::gil_scoped_release release;
        return PipelineConfigOfModel(forest::DeserializeForest(reinterpret_cast<const uint8_t*>(data.data()), data.size()),
                                     base);
      },
      "model"_a, "base"_a = PipelineConfig{},
      "The settings a model file carries (pipeline/model_settings.h): its voxel size, heading rule, mean shift, "
      "limb repairs and joint corrections, on top of `base` (segmentation, carving, threads). model: the file's "
      "bytes. ValueError naming the provenance key for a malformed entry.");

  py::class_<SkeletonPipeline>(m, "SkeletonPipeline",
                               "Frame set to skeletons in one call: segment, carve, turn, classify, joints.")
      .def(py::init([](const Rig& rig, const py::list& backgrounds, const py::bytes& model,
                       const PipelineConfig& config) {
             auto b = BackgroundsOf(rig, backgrounds);
             return std::make_unique<SkeletonPipeline>(rig, std::move(b), PredictorOf(model), config);
           }),
           "rig"_a, "backgrounds"_a, "model"_a, "config"_a = PipelineConfig{},
           "backgrounds: a (H, W) uint16 array a sensor (copied); model: the model file's bytes "
           "(ForestModel.to_bytes()). ValueError for any mismatch (sizes, voxel size, part count).")
      .def(
          "process",
          [](const SkeletonPipeline& p, const py::list& depths, const py::object& earlier) {
            const RigDepths d = RigDepthsOf(p.rig(), depths, "SkeletonPipeline.process");
            EarlierHeadings headings;
            if (!earlier.is_none()) {
              for (const py::handle& item : earlier) {
                const auto t = item.cast<std::tuple<double, Eigen::Vector2d, double>>();
                headings.push_back({{std::get<0>(t), std::get<1>(t)}, std::get<2>(t)});
              }
            }
            py::gil_scoped_release release;
            return p.Process(d.views, std::vector<bool>(d.views.size(), true), headings);
          },
          "depths"_a, "earlier"_a = py::none(),
          "Skeletons of one frame set: a (H, W) uint16 depth image a sensor, in rig order (views, not copied). "
          "earlier: the people's headings in the frame set before, (yaw_rad, pivot_m, evidence) each "
          "(PipelineResult.headings), which the half turns follow (PipelineConfig.heading_evidence_keep); None decides "
          "each frame set afresh. "
          "ValueError for a heading that is not finite. The GIL is released while it runs.")
      .def_property_readonly("config", &SkeletonPipeline::config);
}

}  // namespace voxmocap::bindings
