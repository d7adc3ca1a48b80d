// The single-sensor baseline's depth-pixel forest (Shotton et al. 2011): training with the
// shared trainer, inference, the feature itself, the model file.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>

#include "bindings.h"
#include "voxmocap/core/check.h"
#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/pixel_feature.h"
#include "voxmocap/forest/pixel_predict.h"
#include "voxmocap/forest/trainer.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;
using forest::Forest;

namespace {

struct PixelForestHandle {
  explicit PixelForestHandle(Forest f) : forest(std::move(f)), predictor(forest) {}
  Forest forest;
  forest::PixelForestPredictor predictor;
};

// Checked depth and mask of one image (same shape); `keep` holds the arrays.
forest::PixelImageView ImageOf(const py::object& depth, const py::object& mask, const std::string& name,
                               std::vector<py::array>* keep) {
  auto d = RequireArray<uint16_t>(depth, name + ".depth_mm", {-1, -1});
  auto m = RequireArray<uint8_t>(mask, name + ".mask", {d.shape(0), d.shape(1)});
  if (d.shape(0) > (1 << 16) || d.shape(1) > (1 << 16)) throw py::value_error(name + ": image is too large");
  keep->push_back(d);
  keep->push_back(m);
  return {d.data(), m.data(), static_cast<int>(d.shape(1)), static_cast<int>(d.shape(0))};
}

py::tuple PredictPy(const PixelForestHandle& h, const py::object& depth, const py::object& mask,
                    const py::object& pixels, int num_threads, bool reference) {
  std::vector<py::array> keep;
  const forest::PixelImageView im = ImageOf(depth, mask, "image", &keep);
  auto px = RequireArray<int32_t>(pixels, "pixels", {-1, 2});
  const int64_t n = px.shape(0);
  const int C = h.forest.num_classes;
  std::vector<float> post(static_cast<size_t>(n) * C);
  std::vector<uint8_t> labels(static_cast<size_t>(n));
  {
    py::gil_scoped_release release;
    if (reference) {
      forest::PredictPixelsReference(h.forest, im, px.data(), n, post.data(), labels.data());
    } else {
      h.predictor.Predict(im, px.data(), n, post.data(), labels.data(), num_threads);
    }
  }
  return py::make_tuple(ArrayFromVector(std::move(post), {n, C}), ArrayFromVector(std::move(labels), {n}));
}

}  // namespace

void BindPixel(py::module_& m) {
  py::class_<forest::PixelFeatureConfig>(m, "PixelFeatureConfig",
                                         "The depth-pixel feature's training parameters (see voxmocap.baseline).")
      .def(py::init<>())
      .def_readwrite("max_offset_px_m", &forest::PixelFeatureConfig::max_offset_px_m)
      .def_readwrite("background_m", &forest::PixelFeatureConfig::background_m)
      .def_readwrite("min_threshold_scale_m", &forest::PixelFeatureConfig::min_threshold_scale_m)
      .def_readwrite("max_threshold_scale_m", &forest::PixelFeatureConfig::max_threshold_scale_m)
      .def_readwrite("unary_probability", &forest::PixelFeatureConfig::unary_probability)
      .def("validate", &forest::PixelFeatureConfig::Validate)
      .def("to_json", &forest::PixelFeatureConfig::ToJson);

  py::class_<PixelForestHandle, std::shared_ptr<PixelForestHandle>>(m, "PixelForest",
                                                                    "A trained random forest (depth-pixel feature).")
      .def_property_readonly("num_trees", [](const PixelForestHandle& h) { return h.forest.trees.size(); })
      .def_property_readonly("num_classes", [](const PixelForestHandle& h) { return h.forest.num_classes; })
      .def_property_readonly("max_offset_px_m", [](const PixelForestHandle& h) { return h.forest.pixel_max_offset_px_m; })
      .def_property_readonly("background_m", [](const PixelForestHandle& h) { return h.forest.pixel_background_m; })
      .def_property_readonly("feature_kind", [](const PixelForestHandle& h) { return forest::FeatureKindName(h.forest.feature_kind); })
      .def_property_readonly("max_depth", [](const PixelForestHandle& h) { return h.forest.MaxDepth(); })
      .def_property_readonly("num_nodes", [](const PixelForestHandle& h) { return h.forest.NumNodes(); })
      .def_property_readonly("num_leaves", [](const PixelForestHandle& h) { return h.forest.NumLeaves(); })
      .def_property_readonly("part_table_json", [](const PixelForestHandle& h) { return h.forest.part_table_json; })
      .def_property_readonly("training_config_json", [](const PixelForestHandle& h) { return h.forest.training_config_json; })
      .def_property("provenance_json", [](const PixelForestHandle& h) { return h.forest.provenance_json; },
                    [](PixelForestHandle& h, const std::string& s) { h.forest.provenance_json = s; },
                    "What the data was, and the baseline's joint offsets (JSON object); checked when saved.")
      .def("predict", &PredictPy, "depth_mm"_a, "mask"_a, "pixels"_a, "num_threads"_a = 0, "reference"_a = false,
           "Posteriors (N, num_classes) float32 and argmax labels (N,) uint8 (new arrays) of the foreground "
           "pixels (N, 2) int32 (col, row) of depth_mm (H, W) uint16 with mask (H, W) uint8 (non-zero = the "
           "person), read in place. reference=True runs the plain reference implementation.")
      .def("to_bytes", [](const PixelForestHandle& h) {
             const std::vector<uint8_t> b = forest::SerializeForest(h.forest);
             return py::bytes(reinterpret_cast<const char*>(b.data()), b.size());
           }, "The model file's bytes.")
      .def("save", [](const PixelForestHandle& h, const std::string& path) { forest::SaveForest(h.forest, path); }, "path"_a)
      .def_static("from_bytes", [](const py::bytes& b) {
                    const std::string s = b;
                    return std::make_shared<PixelForestHandle>(
                        forest::DeserializeForest(reinterpret_cast<const uint8_t*>(s.data()), s.size()));
                  }, "data"_a, "A model from a model file's bytes; ValueError for anything invalid or of another kind.")
      .def_static("load", [](const std::string& path) {
                    Forest f;
                    {
                      py::gil_scoped_release release;
                      f = forest::LoadForest(path);
                    }
                    return std::make_shared<PixelForestHandle>(std::move(f));
                  }, "path"_a, "RuntimeError if the file cannot be read, ValueError if it is not a valid pixel model.");

  m.def(
      "train_pixel_forest",
      [](const py::list& images, const forest::TrainConfig& config, const forest::PixelFeatureConfig& pixel_config,
         const py::object& progress) {
        std::vector<py::array> keep;
        std::vector<forest::PixelTrainingImage> views;
        for (size_t f = 0; f < images.size(); ++f) {
          const std::string name = "images[" + std::to_string(f) + "]";
          py::tuple t;
          try {
            t = images[f].cast<py::tuple>();
          } catch (const py::cast_error&) {
            throw py::type_error(name + ": expected a tuple (depth_mm, mask, pixels, labels)");
          }
          if (t.size() != 4) throw py::value_error(name + ": expected (depth_mm, mask, pixels, labels)");
          const forest::PixelImageView im = ImageOf(t[0], t[1], name, &keep);
          auto px = RequireArray<int32_t>(t[2], name + ".pixels", {-1, 2});
          auto lab = RequireArray<uint8_t>(t[3], name + ".labels", {px.shape(0)});
          keep.push_back(px);
          keep.push_back(lab);
          views.push_back({im, px.data(), lab.data(), px.shape(0)});
        }
        forest::ProgressFn fn;
        if (!progress.is_none()) {
          fn = [&progress](const forest::TrainProgress& p) {
            py::gil_scoped_acquire acquire;
            progress(p);
          };
        }
        Forest out;
        {
          py::gil_scoped_release release;
          out = forest::TrainPixelForest(views, config, pixel_config, fn);
        }
        return std::make_shared<PixelForestHandle>(std::move(out));
      },
      "images"_a, "config"_a, "pixel_config"_a = forest::PixelFeatureConfig{}, "progress"_a = py::none(),
      "Trains a depth-pixel forest on images [(depth_mm (H,W) uint16, mask (H,W) uint8, pixels (N,2) int32 "
      "(col, row), labels (N,) uint8)], read in place, with the same trainer as the voxel forest "
      "(config.test_family is forced to THRESHOLD). progress(ForestTrainProgress) once per tree level.");

  m.def(
      "pixel_features",
      [](const py::object& depth, const py::object& mask, const py::object& pixels, const py::object& offsets,
         double background_m) {
        std::vector<py::array> keep;
        const forest::PixelImageView im = ImageOf(depth, mask, "image", &keep);
        auto px = RequireArray<int32_t>(pixels, "pixels", {-1, 2});
        auto off = RequireArray<float>(offsets, "offsets", {-1, 4});
        VOXMOCAP_CHECK(std::isfinite(background_m) && background_m > 0, "background_m must be positive");
        forest::CheckPixelInputs(im, px.data(), px.shape(0));
        const int64_t n = px.shape(0), k = off.shape(0);
        std::vector<float> out(static_cast<size_t>(n * k));
        const float bg = static_cast<float>(background_m);
        {
          py::gil_scoped_release release;
          const int32_t* p = px.data();
          const float* o = off.data();
          for (int64_t i = 0; i < n; ++i) {
            for (int64_t j = 0; j < k; ++j) out[i * k + j] = forest::PixelFeature(im, p[2 * i], p[2 * i + 1], o + 4 * j, bg);
          }
        }
        return ArrayFromVector(std::move(out), {n, k});
      },
      "depth_mm"_a, "mask"_a, "pixels"_a, "offsets"_a, "background_m"_a = 10.0,
      "The depth-pixel feature: values (N, K) float32 (metres, a new array) at the foreground pixels (N, 2) int32 "
      "(col, row) for K offset pairs (K, 4) float32 (ux, uy, vx, vy in pixel metres).");
}

}  // namespace voxmocap::bindings
