// The sensor model of the synthetic studio: clean rendered depth -> what an Xtion delivers.
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/core/check.h"
#include "voxmocap/render/sensor_model.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

void BindSensorModel(py::module_& m) {
  py::class_<SensorModelConfig> cfg(
      m, "SensorModelConfig",
      "Parameters of the structured-light sensor model (Xtion / Kinect v1 defaults); every effect has an "
      "`<effect>_enabled` flag. See cpp/voxmocap/render/sensor_model.h for the models and their sources.");
  cfg.def(py::init<>(), "The defaults: every effect on except interference.")
      .def_static("all_off", &SensorModelConfig::AllOff, "Every effect off: apply_sensor_model is the identity.")
      .def("validate", [](const SensorModelConfig& c) { c.Validate(); },
           "Raises ValueError naming the field ('sensor_model.<field>: ...').")
      .def("to_json", &SensorModelConfig::ToJson)
      .def_static("from_json", &SensorModelConfig::FromJson, "text"_a,
                  "Missing keys take their defaults; unknown keys and bad values raise ValueError.")
      .def(
          "predicted_sigma_z_m",
          [](const SensorModelConfig& c, const Intrinsics& k, double z_m) {
            c.Validate();
            return PredictedDepthSigmaM(k, c, z_m);
          },
          "intrinsics"_a, "z_m"_a,
          "First-order standard deviation (m) of a measured depth at z_m: "
          "sqrt(sigma_d^2 + step^2/12) * z^2 / (f b), with the mm rounding.")
      .def(
          "expected_depth_error",
          [](const SensorModelConfig& c, const Intrinsics& k, double z_m) {
            c.Validate();
            const DepthError e = ExpectedDepthError(k, c, z_m);
            return py::make_tuple(e.mean_m, e.sigma_m);
          },
          "intrinsics"_a, "z_m"_a,
          "(mean_m, sigma_m) of measured minus true depth on a surface at exactly z_m, summed over the "
          "quantisation levels: what apply_sensor_model measures on a fronto-parallel plane.")
      .def(
          "depth_step_m",
          [](const SensorModelConfig& c, const Intrinsics& k, double z_m) {
            c.Validate();
            return DepthStepM(k, c, z_m);
          },
          "intrinsics"_a, "z_m"_a, "The quantisation step of depth at z_m (m): z^2 / (f b steps).")
      .def("__eq__", &SensorModelConfig::operator==)
      .def("__repr__", [](const SensorModelConfig& c) { return "SensorModelConfig(" + c.ToJson() + ")"; })
      .def(py::pickle([](const SensorModelConfig& c) { return c.ToJson(); },
                      [](const std::string& text) { return SensorModelConfig::FromJson(text); }));
#define VOXMOCAP_FIELD(name) cfg.def_readwrite(#name, &SensorModelConfig::name);
  VOXMOCAP_FIELD(baseline_m)
  VOXMOCAP_FIELD(projector_side)
  VOXMOCAP_FIELD(matching_width_px)
  VOXMOCAP_FIELD(range_enabled)
  VOXMOCAP_FIELD(min_range_m)
  VOXMOCAP_FIELD(max_range_m)
  VOXMOCAP_FIELD(quantisation_enabled)
  VOXMOCAP_FIELD(subpixel_steps)
  VOXMOCAP_FIELD(axial_noise_enabled)
  VOXMOCAP_FIELD(sigma_disparity_px)
  VOXMOCAP_FIELD(jump_disparity_px)
  VOXMOCAP_FIELD(lateral_noise_enabled)
  VOXMOCAP_FIELD(lateral_sigma_px)
  VOXMOCAP_FIELD(shadow_enabled)
  VOXMOCAP_FIELD(shadow_tolerance_px)
  VOXMOCAP_FIELD(edge_holes_enabled)
  VOXMOCAP_FIELD(edge_hole_width_px)
  VOXMOCAP_FIELD(edge_hole_probability)
  VOXMOCAP_FIELD(grazing_enabled)
  VOXMOCAP_FIELD(grazing_start_deg)
  VOXMOCAP_FIELD(grazing_full_deg)
  VOXMOCAP_FIELD(interference_enabled)
  VOXMOCAP_FIELD(interference_dropout)
#undef VOXMOCAP_FIELD

  m.def(
      "apply_sensor_model",
      [](const Intrinsics& k, const py::object& depth_mm, const SensorModelConfig& config, uint64_t seed,
         const py::object& overlap_mask) {
        k.Validate("apply_sensor_model: intrinsics");
        auto depth = RequireArray<uint16_t>(depth_mm, "depth_mm", {k.height, k.width});
        py::array_t<uint8_t, py::array::c_style> mask;
        LabelView overlap;
        if (!overlap_mask.is_none()) {
          mask = RequireArray<uint8_t>(overlap_mask, "overlap_mask", {k.height, k.width});
          overlap = {mask.data(), k.width, k.height};
        }
        std::vector<uint16_t> out;
        {
          py::gil_scoped_release release;
          ApplySensorModel(k, {depth.data(), k.width, k.height}, config, seed, &out,
                           overlap_mask.is_none() ? nullptr : &overlap);
        }
        return ArrayFromVector(std::move(out), {k.height, k.width});
      },
      "intrinsics"_a, "depth_mm"_a, "config"_a, "seed"_a, "overlap_mask"_a = py::none(),
      "What a structured-light sensor delivers for a clean depth image: (H, W) uint16 mm (0 = nothing) "
      "-> a new (H, W) uint16 array. Deterministic for a seed (use one per sensor and frame). "
      "overlap_mask (H, W) uint8, nonzero = also lit by another sensor, is needed when "
      "config.interference_enabled.");

  m.def(
      "apply_sensor_model_rig",
      [](const Rig& rig, const py::list& depths, const SensorModelConfig& config, const std::vector<uint64_t>& seeds) {
        const RigDepths d = RigDepthsOf(rig, depths, "apply_sensor_model_rig");
        std::vector<std::vector<uint16_t>> out;
        {
          py::gil_scoped_release release;
          out = ApplySensorModelRig(rig, d.views, config, seeds);
        }
        py::list result;
        for (size_t s = 0; s < out.size(); ++s) {
          const auto& k = rig.sensors[s].intrinsics;
          result.append(ArrayFromVector(std::move(out[s]), {k.height, k.width}));
        }
        return result;
      },
      "rig"_a, "depths"_a, "config"_a, "seeds"_a,
      "apply_sensor_model for every sensor, one sensor a core; seeds[s] for sensor s. New arrays.");

  m.def(
      "overlap_mask",
      [](const Rig& rig, int index, const py::list& depths, double tolerance_m) {
        const RigDepths d = RigDepthsOf(rig, depths, "overlap_mask");
        std::vector<uint8_t> mask;
        {
          py::gil_scoped_release release;
          mask = OverlapMask(rig, index, d.views, tolerance_m);
        }
        const Intrinsics& k = rig.sensors.at(index).intrinsics;
        return ArrayFromVector(std::move(mask), {k.height, k.width});
      },
      "rig"_a, "index"_a, "depths"_a, "tolerance_m"_a = 0.05,
      "(H, W) uint8 mask of sensor `index`: 1 where its surface is also seen (and so lit) by another "
      "sensor of the rig, from one clean depth image per sensor. For apply_sensor_model's overlap_mask.");
}

}  // namespace voxmocap::bindings
