// The random forest: training, inference, the model file, the synthetic scenes.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <memory>

#include "bindings.h"
#include "voxmocap/core/check.h"
#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/predict.h"
#include "voxmocap/forest/synthetic.h"
#include "voxmocap/forest/trainer.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;
using forest::Forest;

namespace {

// A model as Python holds it: the forest plus its compiled predictor, built once.
struct ForestHandle {
  explicit ForestHandle(Forest f) : forest(std::move(f)), predictor(forest) {}
  Forest forest;
  forest::VoxelForestPredictor predictor;
};

forest::OccupancyView OccupancyOf(const py::array_t<uint8_t, py::array::c_style>& a) {
  return {a.data(), Eigen::Vector3i(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)),
                                    static_cast<int>(a.shape(2)))};
}

// Grids beyond int sizes cannot be real; checked before the casts above.
void CheckGridShape(const py::array& a, const std::string& name) {
  for (int k = 0; k < 3; ++k) {
    if (a.shape(k) > (1 << 20)) throw py::value_error(name + ": axis " + std::to_string(k) + " is too large");
  }
}

// A position reference from Python: None (none) or three ints.
void SetReference(forest::OccupancyView& view, const py::object& reference, const std::string& name) {
  if (reference.is_none()) return;
  std::vector<int> r;
  try {
    r = reference.cast<std::vector<int>>();
  } catch (const py::cast_error&) {
    throw py::type_error(name + ": expected three ints (ix, iy, iz) or None");
  }
  if (r.size() != 3) throw py::value_error(name + ": expected three ints (ix, iy, iz), got " + std::to_string(r.size()));
  view.has_reference = true;
  view.reference_vox = Eigen::Vector3i(r[0], r[1], r[2]);
}

py::tuple PredictPy(const ForestHandle& h, const py::object& occupancy, const py::object& indices, int num_threads,
                    forest::GridLayout layout, bool vector_kernel, forest::VectorIsa vector_isa, bool reference,
                    const py::object& position_reference, int num_trees) {
  if (reference && num_trees != 0) throw py::value_error("predict: the reference walks every tree (num_trees must be 0)");
  auto occ = RequireArray<uint8_t>(occupancy, "occupancy", {-1, -1, -1});
  CheckGridShape(occ, "occupancy");
  forest::OccupancyView view = OccupancyOf(occ);
  SetReference(view, position_reference, "position_reference");
  auto idx = RequireArray<int32_t>(indices, "indices", {-1, 3});
  const int64_t n = idx.shape(0);
  const int C = h.forest.num_classes;
  // Left uninitialised: every element is written, so zero-filling (~10 MB at 27 parts) is waste.
  py::array_t<float> post({n, static_cast<int64_t>(C)});
  py::array_t<uint8_t> labels(n);
  float* p = post.mutable_data();
  uint8_t* l = labels.mutable_data();
  {
    py::gil_scoped_release release;
    if (reference) {
      forest::PredictVoxelsReference(h.forest, view, idx.data(), n, p, l);
    } else {
      h.predictor.Predict(view, idx.data(), n, p, l, {num_threads, layout, vector_kernel, vector_isa, num_trees});
    }
  }
  return py::make_tuple(post, labels);
}

py::tuple SceneTuple(forest::SyntheticScene s) {
  const Eigen::Vector3i n = s.size_vox;
  const py::ssize_t count = s.NumOccupied();
  return py::make_tuple(ArrayFromVector(std::move(s.occupancy), {n.x(), n.y(), n.z()}),
                        ArrayFromVector(std::move(s.indices), {count, 3}), ArrayFromVector(std::move(s.labels), {count}));
}

}  // namespace

void BindForest(py::module_& m) {
  py::enum_<forest::TestFamily>(m, "TestFamily", "How a split node tests the feature's bin.")
      .value("THRESHOLD", forest::TestFamily::kThreshold, "bin < tau goes left (the paper's)")
      .value("SUBSET", forest::TestFamily::kSubset, "bin in a learned set goes left");

  py::enum_<forest::GridLayout>(m, "GridLayout", "The occupancy copy that fast inference probes.")
      .value("BIT_PACKED", forest::GridLayout::kBitPacked)
      .value("PADDED_BYTES", forest::GridLayout::kPaddedBytes)
      .value("DIRECT", forest::GridLayout::kDirect)
      .value("AUTO", forest::GridLayout::kAuto, "bit-packed, whichever kernel runs (the default)");
  py::enum_<forest::VectorIsa>(m, "VectorIsa", "The instruction set of a vector inference kernel.")
      .value("BEST", forest::VectorIsa::kBest, "this CPU's default (vector_kernel_name())")
      .value("AVX2", forest::VectorIsa::kAvx2)
      .value("AVX512", forest::VectorIsa::kAvx512);
  m.def("vector_kernel_available", &forest::VectorKernelAvailable,
        "Whether this CPU runs a vector forest inference kernel (AVX2 or AVX-512).");
  m.def("vector_kernel_name", &forest::BestVectorKernelName,
        "The kernel that inference runs by default: 'avx512' where the CPU has it, else 'scalar' (the AVX2 "
        "kernel is slower than the scalar one); the environment variable VOXMOCAP_FOREST_KERNEL=avx2|scalar "
        "sets it instead (read once).");

  py::class_<forest::TrainConfig>(m, "ForestTrainConfig", "Forest training parameters (see voxmocap.forest.ForestConfig).")
      .def(py::init<>())
      .def_readwrite("num_trees", &forest::TrainConfig::num_trees)
      .def_readwrite("max_depth", &forest::TrainConfig::max_depth)
      .def_readwrite("num_candidates", &forest::TrainConfig::num_candidates)
      .def_readwrite("min_samples_leaf", &forest::TrainConfig::min_samples_leaf)
      .def_readwrite("max_split_samples", &forest::TrainConfig::max_split_samples)
      .def_readwrite("level_split_samples", &forest::TrainConfig::level_split_samples)
      .def_readwrite("window_vox", &forest::TrainConfig::window_vox)
      .def_readwrite("position_share", &forest::TrainConfig::position_share)
      .def_readwrite("test_family", &forest::TrainConfig::test_family)
      .def_readwrite("subsample_fraction", &forest::TrainConfig::subsample_fraction)
      .def_readwrite("min_gain_nats", &forest::TrainConfig::min_gain_nats)
      .def_readwrite("seed", &forest::TrainConfig::seed)
      .def_readwrite("num_classes", &forest::TrainConfig::num_classes)
      .def_readwrite("voxel_size_m", &forest::TrainConfig::voxel_size_m)
      .def_readwrite("num_threads", &forest::TrainConfig::num_threads)
      .def("validate", &forest::TrainConfig::Validate)
      .def("to_json", &forest::TrainConfig::ToJson);

  py::class_<forest::TrainProgress>(m, "ForestTrainProgress", "What training reports after each tree level.")
      .def_readonly("tree", &forest::TrainProgress::tree)
      .def_readonly("num_trees", &forest::TrainProgress::num_trees)
      .def_readonly("depth", &forest::TrainProgress::depth)
      .def_readonly("level_nodes", &forest::TrainProgress::level_nodes)
      .def_readonly("level_samples", &forest::TrainProgress::level_samples)
      .def_readonly("tree_nodes", &forest::TrainProgress::tree_nodes)
      .def_readonly("elapsed_s", &forest::TrainProgress::elapsed_s)
      .def_readonly("fraction", &forest::TrainProgress::fraction)
      .def_readonly("message", &forest::TrainProgress::message);

  py::class_<ForestHandle, std::shared_ptr<ForestHandle>>(m, "Forest", "A trained random forest (voxel feature).")
      .def_property_readonly("num_trees", [](const ForestHandle& h) { return h.forest.trees.size(); })
      .def_property_readonly("num_classes", [](const ForestHandle& h) { return h.forest.num_classes; })
      .def_property_readonly("window_vox", [](const ForestHandle& h) { return h.forest.window_vox; })
      .def_property_readonly("voxel_size_m", [](const ForestHandle& h) { return h.forest.voxel_size_m; })
      .def_property_readonly("feature_kind", [](const ForestHandle& h) { return forest::FeatureKindName(h.forest.feature_kind); })
      .def_property_readonly("max_depth", [](const ForestHandle& h) { return h.forest.MaxDepth(); })
      .def_property_readonly("uses_position", [](const ForestHandle& h) { return h.forest.UsesPosition(); },
                             "Whether the model has position tests: predict then needs position_reference.")
      .def_property_readonly("num_nodes", [](const ForestHandle& h) { return h.forest.NumNodes(); })
      .def_property_readonly("num_leaves", [](const ForestHandle& h) { return h.forest.NumLeaves(); })
      .def_property_readonly("part_table_json", [](const ForestHandle& h) { return h.forest.part_table_json; })
      .def_property_readonly("training_config_json", [](const ForestHandle& h) { return h.forest.training_config_json; })
      .def_property("provenance_json", [](const ForestHandle& h) { return h.forest.provenance_json; },
                    [](ForestHandle& h, const std::string& s) { h.forest.provenance_json = s; },
                    "What the data was (JSON object); checked when saved.")
      .def("predict", &PredictPy, "occupancy"_a, "indices"_a, "num_threads"_a = 0,
           "layout"_a = forest::PredictOptions{}.layout, "vector_kernel"_a = true,
           "vector_isa"_a = forest::VectorIsa::kBest, "reference"_a = false, "position_reference"_a = py::none(),
           "num_trees"_a = 0,
           "Posteriors (N, num_classes) float32 and argmax labels (N,) uint8 (new arrays) of the voxels "
           "`indices` (N, 3) int32 of the grid `occupancy` (nx, ny, nz) uint8 (read in place, not copied). "
           "vector_kernel=False runs the scalar kernel where the CPU has a vector one "
           "(vector_kernel_available()); vector_isa picks AVX2 or AVX-512 (one the CPU lacks falls back to the "
           "best below it); no option changes the result. "
           "reference=True runs the plain reference implementation. position_reference: the grid's "
           "(ix, iy, iz) that position tests measure from (position_reference(carved)); a model with "
           "position tests refuses None. num_trees: the first num_trees trees only, averaged over those "
           "(0: every tree).")
      .def("to_bytes", [](const ForestHandle& h) {
             const std::vector<uint8_t> b = forest::SerializeForest(h.forest);
             return py::bytes(reinterpret_cast<const char*>(b.data()), b.size());
           }, "The model file's bytes.")
      .def("save", [](const ForestHandle& h, const std::string& path) { forest::SaveForest(h.forest, path); }, "path"_a)
      .def_static("from_bytes", [](const py::bytes& b) {
                    const std::string s = b;
                    return std::make_shared<ForestHandle>(
                        forest::DeserializeForest(reinterpret_cast<const uint8_t*>(s.data()), s.size()));
                  }, "data"_a, "A model from a model file's bytes; ValueError for anything invalid.")
      .def_static("load", [](const std::string& path) {
                    Forest f;
                    {
                      py::gil_scoped_release release;
                      f = forest::LoadForest(path);
                    }
                    return std::make_shared<ForestHandle>(std::move(f));
                  }, "path"_a, "RuntimeError if the file cannot be read, ValueError if it is not a valid model.");

  m.def(
      "train_forest",
      [](const py::list& frames, const forest::TrainConfig& config, const py::object& progress) {
        std::vector<py::array> keep;  // the arrays stay referenced while C++ reads them
        std::vector<forest::VoxelTrainingFrame> views;
        for (size_t f = 0; f < frames.size(); ++f) {
          const std::string name = "frames[" + std::to_string(f) + "]";
          py::tuple t;
          try {
            t = frames[f].cast<py::tuple>();
          } catch (const py::cast_error&) {
            throw py::type_error(name + ": expected a tuple (occupancy, indices, labels[, position_reference])");
          }
          if (t.size() < 3 || t.size() > 5) {
            throw py::value_error(name + ": expected (occupancy, indices, labels[, position_reference[, mirror_x]])");
          }
          auto occ = RequireArray<uint8_t>(t[0], name + ".occupancy", {-1, -1, -1});
          CheckGridShape(occ, name + ".occupancy");
          auto idx = RequireArray<int32_t>(t[1], name + ".indices", {-1, 3});
          auto lab = RequireArray<uint8_t>(t[2], name + ".labels", {idx.shape(0)});
          forest::OccupancyView view = OccupancyOf(occ);
          if (t.size() >= 4) SetReference(view, t[3], name + ".position_reference");
          bool mirror_x = false;
          if (t.size() == 5) {
            if (!py::isinstance<py::bool_>(t[4])) throw py::type_error(name + ".mirror_x: expected a bool");
            mirror_x = t[4].cast<bool>();
          }
          views.push_back({view, idx.data(), lab.data(), idx.shape(0), mirror_x});
          keep.push_back(occ);
          keep.push_back(idx);
          keep.push_back(lab);
        }
        forest::ProgressFn fn;
        if (!progress.is_none()) {
          fn = [&progress](const forest::TrainProgress& p) {
            py::gil_scoped_acquire acquire;
            progress(p);
          };
        }
        Forest f;
        {
          py::gil_scoped_release release;
          f = forest::TrainVoxelForest(views, config, fn);
        }
        return std::make_shared<ForestHandle>(std::move(f));
      },
      "frames"_a, "config"_a, "progress"_a = py::none(),
      "Trains a forest on frames [(occupancy (nx,ny,nz) uint8, indices (N,3) int32, labels (N,) uint8"
      "[, position_reference (ix, iy, iz)[, mirror_x]])], read in place (views); position tests need the "
      "references. mirror_x=True: the frame is the grid and indices reflected along x (labels and reference "
      "given as the reflection's), without a copy. progress(ForestTrainProgress) is called with the GIL held, once per tree level.");

  m.def(
      "voxel_feature_codes",
      [](const py::object& occupancy, const py::object& indices, const py::object& offsets) {
        auto occ = RequireArray<uint8_t>(occupancy, "occupancy", {-1, -1, -1});
        CheckGridShape(occ, "occupancy");
        auto idx = RequireArray<int32_t>(indices, "indices", {-1, 3});
        auto off = RequireArray<int32_t>(offsets, "offsets", {-1, forest::kVoxelParamsPerNode});
        const forest::OccupancyView g = OccupancyOf(occ);
        forest::CheckPredictInputs(g, idx.data(), idx.shape(0));
        const int64_t n = idx.shape(0), k = off.shape(0);
        std::vector<uint8_t> codes(static_cast<size_t>(n * k));
        {
          py::gil_scoped_release release;
          const int32_t* d = off.data();
          const int32_t* v = idx.data();
#pragma omp parallel for schedule(static)
          for (int64_t i = 0; i < n; ++i) {
            for (int64_t j = 0; j < k; ++j) {
              codes[i * k + j] = static_cast<uint8_t>(
                  forest::VoxelCode(g, v[3 * i], v[3 * i + 1], v[3 * i + 2], d + j * forest::kVoxelParamsPerNode));
            }
          }
        }
        return ArrayFromVector(std::move(codes), {n, k});
      },
      "occupancy"_a, "indices"_a, "offsets"_a,
      "The voxel feature (paper eq. 1): codes (N, K) uint8 of voxels (N, 3) int32 for K offset sets (K, 15) int32 "
      "(dx, dy, dz x 5). A new array.");

  m.def("forest_box_scene", [](uint64_t seed) { return SceneTuple(forest::MakeBoxScene(seed)); }, "seed"_a,
        "The known-answer scene: (occupancy, indices, labels); labels 1 top, 2 bottom, 3 low-x face, 4 inside.");
  m.def("forest_body_scene", [](uint64_t seed) { return SceneTuple(forest::MakeBodyScene(seed)); }, "seed"_a,
        "A solid body-like stand-in: (occupancy, indices, labels) with 11 limb-segment labels.");
  m.attr("FOREST_FORMAT_VERSION") = forest::kForestFormatVersion;
}

}  // namespace voxmocap::bindings
