#include "voxmocap/render/sensor_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "voxmocap/core/check.h"
#include "voxmocap/core/json_util.h"

namespace voxmocap {

using json_util::Json;

// ---------------------------------------------------------------------------------------
// The config: one list of fields for JSON, equality and the unknown-key check.

#define VOXMOCAP_SENSOR_MODEL_FIELDS(X)                                                      \
  X(baseline_m) X(projector_side) X(matching_width_px) X(range_enabled) X(min_range_m)       \
  X(max_range_m) X(quantisation_enabled) X(subpixel_steps) X(axial_noise_enabled)            \
  X(sigma_disparity_px) X(jump_disparity_px) X(lateral_noise_enabled) X(lateral_sigma_px)    \
  X(shadow_enabled) X(shadow_tolerance_px) X(edge_holes_enabled) X(edge_hole_width_px)       \
  X(edge_hole_probability) X(grazing_enabled) X(grazing_start_deg) X(grazing_full_deg)       \
  X(interference_enabled) X(interference_dropout)

namespace {

template <typename Config, typename F>
void ForEachField(Config& c, F&& f) {
#define VOXMOCAP_VISIT(name) f(#name, c.name);
  VOXMOCAP_SENSOR_MODEL_FIELDS(VOXMOCAP_VISIT)
#undef VOXMOCAP_VISIT
}

}  // namespace

SensorModelConfig SensorModelConfig::AllOff() {
  SensorModelConfig c;
  c.range_enabled = false;
  c.quantisation_enabled = false;
  c.axial_noise_enabled = false;
  c.lateral_noise_enabled = false;
  c.shadow_enabled = false;
  c.edge_holes_enabled = false;
  c.grazing_enabled = false;
  c.interference_enabled = false;
  return c;
}

void SensorModelConfig::Validate(const std::string& where) const {
  auto finite_in = [&](double v, double lo, double hi, const char* name) {
    VOXMOCAP_CHECK(std::isfinite(v) && v >= lo && v <= hi,
                   where << "." << name << ": must be in [" << lo << ", " << hi << "], got " << v);
  };
  finite_in(baseline_m, 1e-3, 1.0, "baseline_m");
  VOXMOCAP_CHECK(projector_side == 1 || projector_side == -1,
                 where << ".projector_side: must be +1 (projector at +x) or -1, got " << projector_side);
  VOXMOCAP_CHECK(matching_width_px >= 1 && matching_width_px <= 16384,
                 where << ".matching_width_px: must be in 1..16384, got " << matching_width_px);
  finite_in(min_range_m, 0.0, 65.535, "min_range_m");
  finite_in(max_range_m, 0.0, 65.535, "max_range_m");
  VOXMOCAP_CHECK(min_range_m < max_range_m, where << ".max_range_m: must be above min_range_m ("
                                                  << min_range_m << "), got " << max_range_m);
  VOXMOCAP_CHECK(subpixel_steps >= 1 && subpixel_steps <= 256,
                 where << ".subpixel_steps: must be in 1..256, got " << subpixel_steps);
  finite_in(sigma_disparity_px, 0.0, 10.0, "sigma_disparity_px");
  VOXMOCAP_CHECK(std::isfinite(jump_disparity_px) && jump_disparity_px > 0 && jump_disparity_px <= 1000,
                 where << ".jump_disparity_px: must be in (0, 1000], got " << jump_disparity_px);
  finite_in(lateral_sigma_px, 0.0, 3.0, "lateral_sigma_px");
  finite_in(shadow_tolerance_px, 0.0, 100.0, "shadow_tolerance_px");
  VOXMOCAP_CHECK(edge_hole_width_px >= 1 && edge_hole_width_px <= 4,
                 where << ".edge_hole_width_px: must be in 1..4, got " << edge_hole_width_px);
  finite_in(edge_hole_probability, 0.0, 1.0, "edge_hole_probability");
  finite_in(grazing_start_deg, 0.0, 90.0, "grazing_start_deg");
  finite_in(grazing_full_deg, 0.0, 90.0, "grazing_full_deg");
  VOXMOCAP_CHECK(grazing_start_deg <= grazing_full_deg,
                 where << ".grazing_full_deg: must not be below grazing_start_deg (" << grazing_start_deg
                       << "), got " << grazing_full_deg);
  finite_in(interference_dropout, 0.0, 1.0, "interference_dropout");
}

std::string SensorModelConfig::ToJson() const {
  Json j = Json::object();
  ForEachField(*this, [&](const char* name, const auto& value) { j[name] = value; });
  return j.dump(2);
}

SensorModelConfig SensorModelConfig::FromJson(const std::string& text) {
  const std::string where = "sensor_model";
  const Json j = json_util::Parse(text, where);
  json_util::RequireObject(j, where);
  SensorModelConfig c;
  std::set<std::string> known;
  ForEachField(c, [&](const char* name, auto& value) {
    known.insert(name);
    auto it = j.find(name);
    if (it == j.end()) return;  // a missing key keeps its default
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, bool>) {
      VOXMOCAP_CHECK(it->is_boolean(), where << "." << name << ": expected true or false, got " << it->dump());
      value = it->get<bool>();
    } else if constexpr (std::is_same_v<T, int>) {
      VOXMOCAP_CHECK(it->is_number_integer(), where << "." << name << ": expected an integer, got " << it->dump());
      value = it->get<int>();
    } else {
      value = json_util::FiniteNumber(j, name, where);
    }
  });
  for (auto it = j.begin(); it != j.end(); ++it) {
    VOXMOCAP_CHECK(known.count(it.key()), where << "." << it.key() << ": unknown key");
  }
  c.Validate(where);
  return c;
}

bool SensorModelConfig::operator==(const SensorModelConfig& o) const {
#define VOXMOCAP_EQUAL(name) &&name == o.name
  return true VOXMOCAP_SENSOR_MODEL_FIELDS(VOXMOCAP_EQUAL);
#undef VOXMOCAP_EQUAL
}

double MatchingFocalPx(const Intrinsics& k, const SensorModelConfig& c) {
  return k.fx * static_cast<double>(c.matching_width_px) / k.width;
}

double DepthStepM(const Intrinsics& k, const SensorModelConfig& c, double z_m) {
  return z_m * z_m / (MatchingFocalPx(k, c) * c.baseline_m * c.subpixel_steps);
}

double PredictedDepthSigmaM(const Intrinsics& k, const SensorModelConfig& c, double z_m) {
  double var_d = 0;  // disparity variance, matching px^2
  if (c.axial_noise_enabled) var_d += c.sigma_disparity_px * c.sigma_disparity_px;
  if (c.quantisation_enabled) var_d += 1.0 / (12.0 * c.subpixel_steps * c.subpixel_steps);
  if (!c.axial_noise_enabled && !c.quantisation_enabled) return 0.0;  // the identity
  const double dz_dd = z_m * z_m / (MatchingFocalPx(k, c) * c.baseline_m);
  return std::sqrt(dz_dd * dz_dd * var_d + 1e-6 / 12.0);  // + rounding to whole mm
}

DepthError ExpectedDepthError(const Intrinsics& k, const SensorModelConfig& c, double z_m) {
  VOXMOCAP_CHECK(std::isfinite(z_m) && z_m > 0 && z_m < 65.535, "expected_depth_error: z_m must be in (0, 65.535)");
  const double fb_mm = MatchingFocalPx(k, c) * c.baseline_m * 1000.0;
  const double z_mm = z_m * 1000.0;
  const double d = fb_mm / z_mm;
  const double sigma = c.axial_noise_enabled ? c.sigma_disparity_px : 0.0;
  const double steps = c.subpixel_steps;
  auto round_mm = [](double v) { return std::floor(v + 0.5); };
  DepthError e;
  if (sigma == 0) {  // deterministic
    const double out = c.quantisation_enabled ? round_mm(fb_mm / (std::floor(d * steps + 0.5) / steps)) : z_mm;
    e.mean_m = (out - z_mm) * 1e-3;
    return e;
  }
  auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  double p_sum = 0, m1 = 0, m2 = 0;
  auto add = [&](double p, double out_mm) {
    const double err = out_mm - z_mm;
    p_sum += p;
    m1 += p * err;
    m2 += p * err * err;
  };
  if (c.quantisation_enabled) {
    // Level j (disparity j / steps) takes the noisy disparities in [(j - 1/2), (j + 1/2)) / steps.
    const int lo = static_cast<int>(std::floor((d - 8 * sigma) * steps)) - 1;
    const int hi = static_cast<int>(std::ceil((d + 8 * sigma) * steps)) + 1;
    for (int j = std::max(lo, 1); j <= hi; ++j) {
      const double p = phi(((j + 0.5) / steps - d) / sigma) - phi(((j - 0.5) / steps - d) / sigma);
      add(p, round_mm(fb_mm / (j / steps)));
    }
  } else {
    // Output millimetre m takes the disparities in (fb / (m + 1/2), fb / (m - 1/2)].
    const double spread_mm = 8 * sigma * z_mm * z_mm / fb_mm;
    const int lo = std::max(1, static_cast<int>(z_mm - spread_mm) - 1);
    const int hi = static_cast<int>(z_mm + spread_mm) + 1;
    for (int m = lo; m <= hi; ++m) {
      const double p = phi((fb_mm / (m - 0.5) - d) / sigma) - phi((fb_mm / (m + 0.5) - d) / sigma);
      add(p, m);
    }
  }
  m1 /= p_sum;
  e.mean_m = m1 * 1e-3;
  e.sigma_m = std::sqrt(std::max(0.0, m2 / p_sum - m1 * m1)) * 1e-3;
  return e;
}

// ---------------------------------------------------------------------------------------
// Random numbers: a counter-based hash of (seed, effect, pixel), so results depend neither
// on the thread count nor on which other effects are switched on.

namespace {

inline uint64_t Mix64(uint64_t x) {  // the splitmix64 finaliser
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

enum Stream : uint64_t { kNoise = 1, kLateral = 2, kEdgeHole = 3, kGrazing = 4, kInterference = 5 };

inline uint64_t StreamKey(uint64_t seed, Stream s) { return Mix64(Mix64(seed) ^ (s * 0xD1B54A32D192ED03ull)); }
inline uint64_t Draw(uint64_t key, size_t i) { return Mix64(key + i * 0x9E3779B97F4A7C15ull); }
inline float Uniform(uint64_t r) { return static_cast<float>(r >> 40) * (1.0f / 16777216.0f); }

// Standard normal from 32 random bits: a piecewise-linear inverse CDF through 4097 nodes,
// scaled to unit variance exactly (tails cut beyond about 3.7 sigma). About 2 ns, against
// about 20 for Box-Muller, which matters at 1 M pixels a frame set.
constexpr int kGaussBits = 12;
constexpr int kGaussNodes = 1 << kGaussBits;

struct GaussTable {
  float node[kGaussNodes + 1];
  GaussTable() {
    auto inv_phi = [](double p) {
      double lo = -10, hi = 10;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      return 0.5 * (lo + hi);
    };
    std::vector<double> x(kGaussNodes + 1);
    for (int i = 0; i <= kGaussNodes; ++i) {
      const double p = std::clamp(static_cast<double>(i) / kGaussNodes, 0.25 / kGaussNodes, 1 - 0.25 / kGaussNodes);
      x[i] = inv_phi(p);
    }
    // Variance of the piecewise-linear inverse CDF: mean over bins of (a^2 + ab + b^2) / 3.
    double var = 0;
    for (int i = 0; i < kGaussNodes; ++i) var += (x[i] * x[i] + x[i] * x[i + 1] + x[i + 1] * x[i + 1]) / 3.0;
    const double scale = 1.0 / std::sqrt(var / kGaussNodes);
    for (int i = 0; i <= kGaussNodes; ++i) node[i] = static_cast<float>(x[i] * scale);
  }
};

const GaussTable& Gauss() {
  static const GaussTable table;
  return table;
}

inline float Normal(const GaussTable& t, uint32_t r) {
  const uint32_t i = r >> (32 - kGaussBits);
  const float frac = static_cast<float>(r & ((1u << (32 - kGaussBits)) - 1)) * (1.0f / (1u << (32 - kGaussBits)));
  return t.node[i] + frac * (t.node[i + 1] - t.node[i]);
}

enum Flag : uint8_t { kShadow = 1, kEdgeHoleFlag = 2, kGrazingFlag = 4, kEdge = 8 };
constexpr uint8_t kDrop = kShadow | kEdgeHoleFlag | kGrazingFlag;

// The per-row, per-pixel loops: branch-free, and functions of their own (arguments by
// value, so that no store can alias them), so that GCC vectorises them.
//
// `d` points at a row of the padded disparity image: d[-stride] is the row above,
// d[-1] the left neighbour; -1 outside the image, 0 no reading.

// All-ones or all-zeros, and a float kept or zeroed by it: selects that GCC vectorises
// (it turns `b ? x : y` on floats into branches when the arms could trap).
inline uint32_t Mask(bool b) { return 0u - static_cast<uint32_t>(b); }
inline float Keep(float x, uint32_t mask) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  bits &= mask;
  std::memcpy(&x, &bits, sizeof x);
  return x;
}

// An edge pixel has a neighbour (inside the image) of the other validity, or both valid
// across a jump.
void EdgeRow(const float* d, int stride, int w, float jump, uint8_t* flags) {
  for (int col = 0; col < w; ++col) {
    const float p = d[col];
    const float l = d[col - 1], r = d[col + 1], u = d[col - stride], dn = d[col + stride];
    const bool valid = p > 0;
    const bool edge = ((l >= 0) & (((l > 0) != valid) | (valid & (std::fabs(l - p) > jump)))) |
                      ((r >= 0) & (((r > 0) != valid) | (valid & (std::fabs(r - p) > jump)))) |
                      ((u >= 0) & (((u > 0) != valid) | (valid & (std::fabs(u - p) > jump)))) |
                      ((dn >= 0) & (((dn > 0) != valid) | (valid & (std::fabs(dn - p) > jump))));
    flags[col] |= static_cast<uint8_t>(edge * kEdge);
  }
}

// Normal from the disparity gradient. A plane n.X = rho has inverse depth affine in the
// image, d = f b (n_x x + n_y y + n_z) / rho with x = (u - cx) / fx, y = (v - cy) / fy, so
//   n ~ (fx d_u, fy d_v, d - (u - cx) d_u - (v - cy) d_v),  n . (x, y, 1) = d,
//   cos(angle to the ray)^2 = d^2 / (|n|^2 (1 + x^2 + y^2)),
// exact for planes (distortion neglected). Never differenced across a jump or a hole: a
// neighbour that is not usable is replaced by the pixel itself, and the difference divided
// by the number of usable neighbours (central, one-sided, or no gradient at all).
// Flags the pixels beyond the start angle and keeps |n|^2 |ray|^2 for the ramp.
void GrazingRow(const float* d, int stride, int w, float jump, float fx, float fy, float cx, float ry, float vy,
                const float* ray2_x, float cos2_start, float* n2v2_out, uint8_t* flags) {
  for (int col = 0; col < w; ++col) {
    const float p = d[col];
    const float l = d[col - 1], r = d[col + 1], u = d[col - stride], dn = d[col + stride];
    const uint32_t ml = Mask((l > 0) & (std::fabs(l - p) <= jump)), mr = Mask((r > 0) & (std::fabs(r - p) <= jump));
    const uint32_t mu = Mask((u > 0) & (std::fabs(u - p) <= jump)), md = Mask((dn > 0) & (std::fabs(dn - p) <= jump));
    const float su = 1.0f - Keep(0.5f, ml & mr), sv = 1.0f - Keep(0.5f, mu & md);
    const float gu = su * (Keep(r - p, mr) + Keep(p - l, ml)), gv = sv * (Keep(dn - p, md) + Keep(p - u, mu));
    const float nx = fx * gu, ny = fy * gv;
    const float nz = p - (static_cast<float>(col) - cx) * gu - ry * gv;
    const float n2v2 = (nx * nx + ny * ny + nz * nz) * (vy + ray2_x[col]);
    const uint32_t usable = Mask(p > 0) & (ml | mr) & (mu | md);
    n2v2_out[col] = n2v2;
    flags[col] |= static_cast<uint8_t>(usable & Mask(p * p < cos2_start * n2v2) & kGrazingFlag);
  }
}

// The far side of a jump: a nearer neighbour up to `width` pixels away along the row or
// the column.
void FarSideRow(const float* d, int stride, int w, float jump, int width, uint8_t* flags) {
  for (int s = 1; s <= width; ++s) {
    const float* left = d - s;
    const float* right = d + s;
    const float* up = d - static_cast<ptrdiff_t>(s) * stride;
    const float* down = d + static_cast<ptrdiff_t>(s) * stride;
    for (int col = 0; col < w; ++col) {
      const float p = d[col];
      const bool far_side = (p > 0) & ((left[col] - p > jump) | (right[col] - p > jump) | (up[col] - p > jump) |
                                       (down[col] - p > jump));
      flags[col] |= static_cast<uint8_t>(far_side * kEdgeHoleFlag);
    }
  }
}

// Noise, quantisation, range and rounding of one row of (possibly jittered, 0 = dropped)
// clean depths `mm`. Staged so that the divisions vectorise; `d` and `z` are scratch rows.
struct MeasureParams {
  bool perturb, quantise;
  float fb_mm, sigma_d, steps, inv_steps, min_mm, max_mm;
  uint64_t key_noise;
};

void MeasureRow(const uint16_t* mm, int w, size_t base, const MeasureParams& prm, const GaussTable& gauss, float* d,
                float* z, uint16_t* out) {
  const float min_mm = prm.min_mm, max_mm = prm.max_mm;
  if (!prm.perturb) {
    for (int col = 0; col < w; ++col) {
      const float v = static_cast<float>(mm[col]);
      out[col] = static_cast<uint16_t>(Mask((v >= min_mm) & (v <= max_mm)) & mm[col]);
    }
    return;
  }
  const float fb = prm.fb_mm, steps = prm.steps, inv_steps = prm.inv_steps, sigma_d = prm.sigma_d;
  for (int col = 0; col < w; ++col) d[col] = fb / static_cast<float>(mm[col]);  // inf where 0
  for (int col = 0; col < w; ++col) d[col] = Keep(d[col], Mask(mm[col] != 0));
  if (sigma_d > 0) {
    // One hash gives the noise of two pixels (pixel pairs 2j, 2j + 1 of the image).
    for (int col = 0; col < w; ++col) {
      const size_t i = base + col;
      const uint64_t r = Draw(prm.key_noise, i >> 1);
      d[col] += sigma_d * Normal(gauss, static_cast<uint32_t>(r >> ((i & 1) * 32)));
    }
  }
  if (prm.quantise) {
    // Round to the nearest step by truncation: d < 0 (no reading) becomes <= 0 as well.
    for (int col = 0; col < w; ++col) {
      d[col] = static_cast<float>(static_cast<int>(std::min(d[col], 1e6f) * steps + 0.5f)) * inv_steps;
    }
  }
  for (int col = 0; col < w; ++col) z[col] = fb / d[col];
  for (int col = 0; col < w; ++col) {
    const float v = z[col];
    const uint32_t ok = Mask((mm[col] != 0) & (d[col] > 0) & (v >= min_mm) & (v <= max_mm) & (v < 65535.0f));
    out[col] = static_cast<uint16_t>(static_cast<int>(Keep(v, ok) + 0.5f));
  }
}

// Projector shadow of one row, in disparity space.
//
// Camera at the origin, projector at (s b, 0, 0) (s = projector_side), both rectified with
// the camera's intrinsics, so a point's epipolar line is its image row. A surface point
// X = z ((u - cx) / f, (v - cy) / f, 1) seen at column u lands in the projector at column
//     u_p = f (X_x - s b) / z + cx = u - s d,   d = f b / z (disparity, image px).
// The points of the projector ray through u_p are, in the camera image, the points
// (u'', d'') with u'' = u_p + s d'': a line of slope s in (u, d). Walking from X towards the
// projector, d'' grows from d to infinity, so the ray runs over the columns on the
// projector side of u (u'' > u for s = +1). The ray passes behind the visible surface at a
// column u' (farther from the camera than the surface there) exactly when the surface's
// disparity is larger than the ray's: d(u') > s (u' - u_p), i.e. u'_p = u' - s d(u') lies
// on the far side of u_p (u'_p < u_p for s = +1). Taking the surfaces to be solid behind
// what the camera sees (the z-buffer assumption of shadow maps), the ray is then blocked:
//     X is shadowed  <=>  some valid u' on the projector side has s u'_p < s u_p.
// One scan from the projector side, keeping the extreme u'_p seen so far, decides a row in
// O(W). For a box in front of a wall the strip of wall shadowed next to the box's edge (on
// the side away from the projector) is f b (1 / z_near - 1 / z_far) pixels wide. A surface
// seen from its back by the projector (u_p running backwards) is shadowed too. Limitation:
// an object thinner than its shadow offset (a finger before a far wall) also shadows the
// lit gap between itself and its shadow.
void ShadowRow(const float* d, int width, int side, float tolerance, uint8_t* flags) {
  if (side > 0) {
    float extreme = std::numeric_limits<float>::infinity();
    for (int u = width - 1; u >= 0; --u) {
      if (d[u] <= 0) continue;
      const float up = static_cast<float>(u) - d[u];
      if (up > extreme + tolerance) flags[u] |= kShadow;
      extreme = std::min(extreme, up);
    }
  } else {
    float extreme = -std::numeric_limits<float>::infinity();
    for (int u = 0; u < width; ++u) {
      if (d[u] <= 0) continue;
      const float up = static_cast<float>(u) + d[u];
      if (up < extreme - tolerance) flags[u] |= kShadow;
      extreme = std::max(extreme, up);
    }
  }
}

}  // namespace

void ApplySensorModel(const Intrinsics& k, const DepthView& clean, const SensorModelConfig& c, uint64_t seed,
                      std::vector<uint16_t>* out, const LabelView* overlap) {
  c.Validate();
  k.Validate("apply_sensor_model: intrinsics");
  VOXMOCAP_CHECK(clean.data != nullptr, "apply_sensor_model: depth image has no data");
  VOXMOCAP_CHECK(clean.width == k.width && clean.height == k.height,
                 "apply_sensor_model: depth image is " << clean.width << "x" << clean.height
                                                       << ", intrinsics are " << k.width << "x" << k.height);
  if (c.interference_enabled) {
    VOXMOCAP_CHECK(overlap != nullptr && overlap->data != nullptr,
                   "apply_sensor_model: interference_enabled needs an overlap mask");
    VOXMOCAP_CHECK(overlap->width == k.width && overlap->height == k.height,
                   "apply_sensor_model: overlap mask is " << overlap->width << "x" << overlap->height
                                                          << ", intrinsics are " << k.width << "x" << k.height);
  }
  const int w = k.width, h = k.height;
  const size_t n = static_cast<size_t>(w) * h;
  out->resize(n);
  uint16_t* result = out->data();
  const uint16_t* src = clean.data;

  const bool lateral = c.lateral_noise_enabled && c.lateral_sigma_px > 0;
  const bool need_flags = lateral || c.shadow_enabled || c.edge_holes_enabled || c.grazing_enabled;
  const bool perturb = c.axial_noise_enabled || c.quantisation_enabled;

  // Disparity in image pixels (geometry) and in matching pixels (noise, quantisation).
  const float fb_img_mm = static_cast<float>(k.fx * c.baseline_m * 1000.0);
  const float fb_match_mm = static_cast<float>(MatchingFocalPx(k, c) * c.baseline_m * 1000.0);
  const float steps = static_cast<float>(c.subpixel_steps);
  const float sigma_d = c.axial_noise_enabled ? static_cast<float>(c.sigma_disparity_px) : 0.0f;
  const float jump = static_cast<float>(c.jump_disparity_px);
  const float min_mm = c.range_enabled ? static_cast<float>(c.min_range_m * 1000.0) : 0.0f;
  const float max_mm = c.range_enabled ? static_cast<float>(c.max_range_m * 1000.0) : 65535.0f;
  const int radius = lateral ? std::clamp(static_cast<int>(std::ceil(2.0 * c.lateral_sigma_px)), 1, 3) : 0;
  const float sigma_l = static_cast<float>(c.lateral_sigma_px);
  const float hole_p = static_cast<float>(c.edge_hole_probability);
  const float interference_p = static_cast<float>(c.interference_dropout);
  const float fx = static_cast<float>(k.fx), fy = static_cast<float>(k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);

  // Grazing: drop probability against cos(angle), tabulated on [0, cos(start)].
  constexpr int kRampSize = 1024;
  const double cos_start = std::cos(c.grazing_start_deg * M_PI / 180.0);
  const float cos2_start = static_cast<float>(cos_start * cos_start);
  std::array<float, kRampSize + 1> ramp{};
  if (c.grazing_enabled) {
    const double span = c.grazing_full_deg - c.grazing_start_deg;
    for (int i = 0; i <= kRampSize; ++i) {
      const double angle = std::acos(cos_start * i / kRampSize) * 180.0 / M_PI;
      ramp[i] = span > 0 ? static_cast<float>(std::clamp((angle - c.grazing_start_deg) / span, 0.0, 1.0)) : 1.0f;
    }
  }
  const float ramp_scale = static_cast<float>(kRampSize / std::max(cos_start, 1e-9));

  const uint64_t key_noise = StreamKey(seed, kNoise), key_lateral = StreamKey(seed, kLateral),
                 key_hole = StreamKey(seed, kEdgeHole), key_grazing = StreamKey(seed, kGrazing),
                 key_interference = StreamKey(seed, kInterference);
  const GaussTable& gauss = Gauss();
  const MeasureParams measure{perturb, c.quantisation_enabled, fb_match_mm, sigma_d, steps, 1.0f / steps,
                              min_mm, max_mm, key_noise};

  // The disparity image with a border of kPad pixels of -1 ("outside the image"), so that
  // every neighbour read is in bounds and the per-row loops vectorise. Scratch buffers are
  // kept per calling thread between calls (a frame set is three calls).
  constexpr int kPad = 4;
  const int stride = w + 2 * kPad;
  thread_local std::vector<float> disparity;
  thread_local std::vector<uint8_t> flags, near_h;
  if (need_flags) {
    disparity.resize(static_cast<size_t>(stride) * (h + 2 * kPad));
    flags.resize(n);
    if (lateral) near_h.resize(n);
  }
  float* const disp0 = need_flags ? disparity.data() + static_cast<size_t>(kPad) * stride + kPad : nullptr;
  uint8_t* const flag = flags.data();
  uint8_t* const near = near_h.data();
  std::vector<float> ray2_x(w), ray2_y(h);  // squared pinhole ray slopes
  for (int col = 0; col < w; ++col) ray2_x[col] = static_cast<float>(std::pow((col - k.cx) / k.fx, 2));
  for (int row = 0; row < h; ++row) ray2_y[row] = static_cast<float>(std::pow((row - k.cy) / k.fy, 2));

#pragma omp parallel
  {
    std::vector<float> n2v2_buffer(need_flags ? w : 0);
    std::vector<uint8_t> near_row(lateral ? w : 0);
    std::vector<uint16_t> mm_row(w);
    std::vector<float> d_row(w), z_row(w);
    if (need_flags) {
#pragma omp for schedule(static)
      for (int row = -kPad; row < h + kPad; ++row) {
        float* dr = disp0 + static_cast<ptrdiff_t>(row) * stride;
        std::fill(dr - kPad, dr, -1.0f);
        std::fill(dr + w, dr + w + kPad, -1.0f);
        if (row < 0 || row >= h) {
          std::fill(dr, dr + w, -1.0f);
          continue;
        }
        const uint16_t* sr = src + static_cast<size_t>(row) * w;
        // Two loops, so that both vectorise (GCC will not if-convert a division).
        for (int col = 0; col < w; ++col) dr[col] = fb_img_mm / static_cast<float>(sr[col]);
        for (int col = 0; col < w; ++col) dr[col] = sr[col] ? dr[col] : 0.0f;
      }

#pragma omp for schedule(static)
      for (int row = 0; row < h; ++row) {
        const float* dr = disp0 + static_cast<ptrdiff_t>(row) * stride;
        uint8_t* fr = flag + static_cast<size_t>(row) * w;
        const float ry = static_cast<float>(row) - cy;
        const float vy = 1.0f + ray2_y[row];
        float* n2v2_row = n2v2_buffer.data();
        std::fill(fr, fr + w, 0);
        if (lateral) EdgeRow(dr, stride, w, jump, fr);
        if (c.grazing_enabled) GrazingRow(dr, stride, w, jump, fx, fy, cx, ry, vy, ray2_x.data(), cos2_start, n2v2_row, fr);
        if (c.edge_holes_enabled) FarSideRow(dr, stride, w, jump, c.edge_hole_width_px, fr);
        // The random part, only for the candidates.
        const size_t base = static_cast<size_t>(row) * w;
        for (int col = 0; col < w; ++col) {
          uint8_t f = fr[col];
          if (!(f & (kEdgeHoleFlag | kGrazingFlag))) continue;
          if ((f & kEdgeHoleFlag) && !(Uniform(Draw(key_hole, base + col)) < hole_p)) f &= ~kEdgeHoleFlag;
          if (f & kGrazingFlag) {
            const float d = dr[col];
            const float x = std::sqrt(d * d / n2v2_row[col]) * ramp_scale;  // n2v2 > d^2 > 0 here
            const float p = ramp[std::min(static_cast<int>(x), kRampSize)];
            if (p < 1.0f && !(Uniform(Draw(key_grazing, base + col)) < p)) f &= ~kGrazingFlag;
          }
          fr[col] = f;
        }
        if (c.shadow_enabled) {
          ShadowRow(dr, w, c.projector_side, static_cast<float>(c.shadow_tolerance_px), fr);
        }
        if (lateral) {  // horizontal half of the dilation of the edge pixels by `radius`
          uint8_t* nr = near + base;
          std::fill(nr, nr + w, 0);
          for (int off = -radius; off <= radius; ++off) {
            const int lo = std::max(0, -off), hi = std::min(w, w - off);
            for (int col = lo; col < hi; ++col) nr[col] |= fr[col + off] & kEdge;
          }
        }
      }
    }

#pragma omp for schedule(static)
    for (int row = 0; row < h; ++row) {
      const size_t base = static_cast<size_t>(row) * w;
      if (lateral) {  // vertical half of the dilation
        std::fill(near_row.begin(), near_row.end(), 0);
        for (int rr = std::max(0, row - radius); rr <= std::min(h - 1, row + radius); ++rr) {
          const uint8_t* nr = near + static_cast<size_t>(rr) * w;
          for (int col = 0; col < w; ++col) near_row[col] |= nr[col];
        }
      }
      // The source depth of every pixel: jittered near edges, 0 where dropped.
      uint16_t* m = mm_row.data();
      std::copy(src + base, src + base + w, m);
      if (lateral) {
        for (int col = 0; col < w; ++col) {
          if (!near_row[col]) continue;  // near an edge: read the pixel at a random offset
          const uint64_t r = Draw(key_lateral, base + col);
          // Rounded to the nearest pixel (|sigma_l * N| < 12, so the shifted value is positive).
          const int dx = std::clamp(static_cast<int>(sigma_l * Normal(gauss, static_cast<uint32_t>(r)) + 16.5f) - 16,
                                    -radius, radius);
          const int dy = std::clamp(static_cast<int>(sigma_l * Normal(gauss, static_cast<uint32_t>(r >> 32)) + 16.5f) - 16,
                                    -radius, radius);
          const int cc = std::clamp(col + dx, 0, w - 1), rr = std::clamp(row + dy, 0, h - 1);
          m[col] = src[static_cast<size_t>(rr) * w + cc];
        }
      }
      if (need_flags) {
        const uint8_t* fr = flag + base;
        for (int col = 0; col < w; ++col) m[col] = (fr[col] & kDrop) ? 0 : m[col];
      }
      if (c.interference_enabled) {
        const uint8_t* o = overlap->data + base;
        for (int col = 0; col < w; ++col) {
          if (o[col] && m[col] && Uniform(Draw(key_interference, base + col)) < interference_p) m[col] = 0;
        }
      }
      MeasureRow(m, w, base, measure, gauss, d_row.data(), z_row.data(), result + base);
    }
  }
}

std::vector<uint16_t> ApplySensorModel(const Intrinsics& k, const DepthView& clean, const SensorModelConfig& c,
                                       uint64_t seed, const LabelView* overlap) {
  std::vector<uint16_t> out;
  ApplySensorModel(k, clean, c, seed, &out, overlap);
  return out;
}

std::vector<uint8_t> OverlapMask(const Rig& rig, int index, const std::vector<DepthView>& depths,
                                 double tolerance_m) {
  VOXMOCAP_CHECK(index >= 0 && index < static_cast<int>(rig.sensors.size()),
                 "overlap_mask: sensor index " << index << " is not in 0.." << rig.sensors.size() - 1);
  VOXMOCAP_CHECK(depths.size() == rig.sensors.size(),
                 "overlap_mask: " << depths.size() << " depth images for " << rig.sensors.size() << " sensors");
  VOXMOCAP_CHECK(std::isfinite(tolerance_m) && tolerance_m > 0, "overlap_mask: tolerance_m must be positive");
  for (size_t s = 0; s < depths.size(); ++s) {
    CheckImageSize(rig.sensors[s], depths[s].width, depths[s].height, "overlap_mask: depths[" + std::to_string(s) + "]");
    VOXMOCAP_CHECK(depths[s].data != nullptr, "overlap_mask: depths[" << s << "] has no data");
  }
  const Sensor& self = rig.sensors[index];
  const Intrinsics& k = self.intrinsics;
  std::vector<Eigen::Matrix4d> other_from_self;
  std::vector<int> others;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    if (static_cast<int>(s) == index) continue;
    others.push_back(static_cast<int>(s));
    other_from_self.push_back(rig.sensors[s].CameraFromWorld() * self.world_from_camera);
  }
  std::vector<uint8_t> mask(static_cast<size_t>(k.width) * k.height, 0);
  const DepthView& own = depths[index];
#pragma omp parallel for schedule(static)
  for (int row = 0; row < k.height; ++row) {
    for (int col = 0; col < k.width; ++col) {
      const uint16_t mm = own.at(col, row);
      if (!mm) continue;
      const Eigen::Vector2d xy = k.Unproject(col, row);
      const Eigen::Vector4d p(xy.x() * mm * 1e-3, xy.y() * mm * 1e-3, mm * 1e-3, 1.0);
      for (size_t o = 0; o < others.size(); ++o) {
        const Eigen::Vector4d q = other_from_self[o] * p;
        if (q.z() <= 0) continue;
        const Sensor& other = rig.sensors[others[o]];
        const Eigen::Vector2d uv = other.intrinsics.Project(q.head<3>());
        int cc, rr;
        if (!PixelOf(other.intrinsics, uv.x(), uv.y(), &cc, &rr)) continue;
        const uint16_t seen = depths[others[o]].at(cc, rr);
        if (seen && std::fabs(seen * 1e-3 - q.z()) < tolerance_m) {
          mask[static_cast<size_t>(row) * k.width + col] = 1;
          break;
        }
      }
    }
  }
  return mask;
}

}  // namespace voxmocap

namespace voxmocap {

std::vector<std::vector<uint16_t>> ApplySensorModelRig(const Rig& rig, const std::vector<DepthView>& clean,
                                                       const SensorModelConfig& c, const std::vector<uint64_t>& seeds) {
  const int n = static_cast<int>(rig.sensors.size());
  VOXMOCAP_CHECK(static_cast<int>(clean.size()) == n && static_cast<int>(seeds.size()) == n,
                 "apply_sensor_model_rig: need one image and one seed per sensor (" << n << ")");
  c.Validate();
  for (int s = 0; s < n; ++s) CheckImageSize(rig.sensors[s], clean[s].width, clean[s].height, "apply_sensor_model_rig");
  std::vector<std::vector<uint16_t>> out(n);
  std::vector<std::string> errors(n);
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < n; ++s) {
    try {
      ApplySensorModel(rig.sensors[s].intrinsics, clean[s], c, seeds[s], &out[s]);
    } catch (const std::exception& e) {
      errors[s] = e.what();
    }
  }
  for (const auto& e : errors) VOXMOCAP_CHECK(e.empty(), e);
  return out;
}

}  // namespace voxmocap
