// The sensor model of the synthetic studio: turns a clean rendered depth image (uint16 mm,
// 0 = nothing) into what a structured-light Asus Xtion / Kinect v1 delivers.
//
// Every effect has an enable flag; all parameters live in SensorModelConfig (JSON form in
// ToJson / FromJson). The effects, in the order they act on a pixel:
//
//  1. Lateral noise at edges: pixels near a depth discontinuity take the depth of the pixel
//     at a random offset (dx, dy) ~ round(N(0, lateral_sigma_px^2)) per axis, so the edge
//     jitters by about lateral_sigma_px (Nguyen et al. 2012 measure ~0.8 px lateral noise).
//  2. Holes computed from the clean image at the pixel itself:
//     - projector shadow: surface points the IR projector cannot light (derivation in
//       sensor_model.cc, ShadowRow),
//     - thin holes on the far side of large depth jumps (the correlation window straddles
//       the edge and fails),
//     - dropout at grazing angles, with a linear ramp of probability between
//       grazing_start_deg and grazing_full_deg (normals from the back-projected clean image),
//     - optional interference dropout where another sensor's pattern also falls
//       (per-pixel mask, see OverlapMask).
//  3. Axial noise: Gaussian noise of sigma_disparity_px on the disparity d = f * b / z.
//  4. Disparity quantisation in 1 / subpixel_steps pixel steps, z = f * b / d, so the depth
//     step grows as z^2 (1.17 cm at 2 m with f = 570.3 px, b = 7.5 cm, 1/8 px).
//  5. Range limits on the measured depth, then rounding to whole millimetres.
//
// f above is the focal length at the image width the sensor matches at (matching_width_px,
// 640 for the Xtion; a 320x240 image gets the 640x480 disparity steps).
//
// Deterministic for a seed whatever the thread count: every random number is a hash of
// (seed, effect, pixel index). Pass a different seed per sensor and frame.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "voxmocap/core/depth_frame.h"
#include "voxmocap/core/intrinsics.h"
#include "voxmocap/core/rig.h"

namespace voxmocap {

struct SensorModelConfig {
  // Structured-light geometry. The IR projector sits baseline_m from the IR camera along
  // the camera's x axis: projector_side = +1 at +x (image right), -1 at -x. Kinect v1 and
  // Xtion: about 7.5 cm (Khoshelham & Elberink 2012).
  double baseline_m = 0.075;
  int projector_side = +1;
  // Image width at which disparity is matched and quantised (the Xtion's 640).
  int matching_width_px = 640;

  // 1. Range limits (Kinect for Windows default mode 0.8-4.0 m; Xtion spec sheet 0.8-3.5 m).
  bool range_enabled = true;
  double min_range_m = 0.8;
  double max_range_m = 4.0;

  // 2. Disparity quantisation (Kinect v1: 1/8 px sub-pixel disparity).
  bool quantisation_enabled = true;
  int subpixel_steps = 8;

  // 3. Axial noise: Gaussian on disparity before quantisation, in pixels. 0.055 px plus the
  // 1/8 px quantisation (0.036 px std) gives 0.066 px in total: sigma_z = 1.5 mm at 1 m,
  // 6.2 mm at 2 m, 13.8 mm at 3 m, 3.8 cm at 5 m, which matches Nguyen et al. 2012
  // (0.0012 + 0.0019 (z - 0.4)^2 m: 1.9 / 6.1 / 14.0 mm) and Khoshelham & Elberink 2012
  // (about 4 cm at 5 m).
  bool axial_noise_enabled = true;
  double sigma_disparity_px = 0.055;

  // Depth discontinuity: neighbours whose disparities (image pixels) differ by more than
  // this (1 px: 2.3 cm at 1 m, 9 cm at 2 m, 21 cm at 3 m). Used by lateral noise, edge
  // holes and the normal estimate (which does not difference across a jump).
  double jump_disparity_px = 1.0;

  // 4. Lateral noise at edges (Nguyen et al. 2012: about 0.8 px for angles under 60 deg).
  bool lateral_noise_enabled = true;
  double lateral_sigma_px = 0.8;

  // 5a. Projector shadow. A pixel is shadowed when a nearer surface on the projector side
  // covers its projector ray by more than shadow_tolerance_px (projector pixels).
  bool shadow_enabled = true;
  double shadow_tolerance_px = 0.25;

  // 5b. Holes on the far side of a jump: pixels within edge_hole_width_px (along rows and
  // columns) of a nearer neighbour, each dropped with edge_hole_probability.
  bool edge_holes_enabled = true;
  int edge_hole_width_px = 1;
  double edge_hole_probability = 0.5;

  // 6. Grazing-angle dropout: angle between the surface normal and the viewing ray; no
  // drop below grazing_start_deg, certain drop from grazing_full_deg, linear in between
  // (Nguyen et al. 2012: depth degrades quickly beyond 60-70 deg).
  bool grazing_enabled = true;
  double grazing_start_deg = 70.0;
  double grazing_full_deg = 85.0;

  // 7. Interference of several sensors (off by default): pixels of the overlap mask (lit by
  // another sensor's projector too) are dropped with this probability. A qualitative
  // figure: multi-Kinect setups report scattered holes where patterns overlap (Maimone &
  // Fuchs 2012, Butler et al. 2012), not a measured rate.
  bool interference_enabled = false;
  double interference_dropout = 0.15;

  // Every effect switched off: ApplySensorModel is then the identity.
  static SensorModelConfig AllOff();

  // Throws std::invalid_argument naming the field ("sensor_model.min_range_m: ...").
  void Validate(const std::string& where = "sensor_model") const;

  // A flat JSON object with the field names above. FromJson takes missing keys from the
  // defaults and rejects unknown keys (a typo must not pass silently), then validates.
  std::string ToJson() const;
  static SensorModelConfig FromJson(const std::string& text);

  bool operator==(const SensorModelConfig& other) const;
};

// Focal length (px) of the disparity matching for images of intrinsics `k`.
double MatchingFocalPx(const Intrinsics& k, const SensorModelConfig& c);

// The depth step of the disparity quantisation at depth z_m: z^2 / (f b steps), metres.
double DepthStepM(const Intrinsics& k, const SensorModelConfig& c, double z_m);

// The standard deviation (metres) of a measured depth on a surface at z_m, to first order:
// sqrt(sigma_disparity^2 [if axial noise] + (1/steps)^2 / 12 [if quantised]) * z^2 / (f b),
// combined with the output rounding to whole mm ((1 mm)^2 / 12). Both rounding terms treat
// the error as uniform and independent of the signal (Sheppard), which holds on average over
// depths; at one fixed depth the nearest levels and their rounding to mm are fixed, and the
// true spread differs by up to about 9 % (1 m: 1.43 mm against 1.56 mm; 2 m: 6.12 against
// 6.16; 3 m: 13.53 against 13.84). ExpectedDepthError gives the exact figure for one depth.
// Without axial noise a fixed depth goes to a fixed level: the quantisation term is then a
// spread over many depths, not a noise.
double PredictedDepthSigmaM(const Intrinsics& k, const SensorModelConfig& c, double z_m);

// The exact mean and standard deviation (metres) of the measured-minus-true depth that the
// model gives on a surface at exactly z_m (a whole number of mm, as the renderer delivers),
// with axial noise and quantisation as configured: a sum over the disparity levels (or, without
// quantisation, over the output millimetres) of their Gaussian probabilities. At a fixed depth
// the quantisation is not a uniform error: the nearest level and its rounding to whole mm
// are fixed, so this differs from PredictedDepthSigmaM by up to about 10 % at 1 m (1.43 mm
// against 1.56 mm) and agrees with what ApplySensorModel measures on a plane within 1 %.
struct DepthError {
  double mean_m = 0;
  double sigma_m = 0;
};
DepthError ExpectedDepthError(const Intrinsics& k, const SensorModelConfig& c, double z_m);

// The sensor model: a new image of the same size. `overlap` (optional, same size, nonzero =
// also lit by another sensor's projector) is used only when interference is enabled.
// Throws std::invalid_argument for a bad config, intrinsics or image size.
std::vector<uint16_t> ApplySensorModel(const Intrinsics& k, const DepthView& clean,
                                       const SensorModelConfig& c, uint64_t seed,
                                       const LabelView* overlap = nullptr);
// The same, into `out` (resized; its capacity is reused from call to call).
void ApplySensorModel(const Intrinsics& k, const DepthView& clean, const SensorModelConfig& c,
                      uint64_t seed, std::vector<uint16_t>* out, const LabelView* overlap = nullptr);

// The interference mask of sensor `index`: 1 where the surface it sees is also seen by
// another sensor of the rig (within tolerance_m along that sensor's optical axis), i.e. lit
// by that sensor's projector too; the projector is taken to sit at its camera (the 7.5 cm
// baseline is small against the room). `depths` holds one clean image per sensor.
std::vector<uint8_t> OverlapMask(const Rig& rig, int index, const std::vector<DepthView>& depths,
                                 double tolerance_m = 0.05);

}  // namespace voxmocap

namespace voxmocap {

// ApplySensorModel for every sensor of a rig at once, one sensor a core (the passes
// inside each image then run on that core alone: no waits between them), seeds[s] for
// sensor s. Faster than one call per sensor whenever the images outnumber one.
std::vector<std::vector<uint16_t>> ApplySensorModelRig(const Rig& rig, const std::vector<DepthView>& clean,
                                                       const SensorModelConfig& c, const std::vector<uint64_t>& seeds);

}  // namespace voxmocap
