#include "voxmocap/segment/foreground.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include <immintrin.h>

#include <opencv2/imgproc.hpp>

#include "voxmocap/core/check.h"

namespace voxmocap {

void SegmentConfig::Validate() const {
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  VOXMOCAP_CHECK(nonneg(margin_m), "segment.margin_m: must be >= 0, got " << margin_m);
  VOXMOCAP_CHECK(nonneg(margin_per_m2), "segment.margin_per_m2: must be >= 0, got " << margin_per_m2);
  VOXMOCAP_CHECK(volume_min_m.allFinite() && volume_max_m.allFinite() &&
                     (volume_min_m.array() < volume_max_m.array()).all(),
                 "segment.volume_min_m/volume_max_m: must be finite with min < max on every axis");
  VOXMOCAP_CHECK(open_radius_px >= 0 && open_radius_px <= 10,
                 "segment.open_radius_px: must be in 0..10, got " << open_radius_px);
  VOXMOCAP_CHECK(nonneg(depth_jump_m) && depth_jump_m > 0, "segment.depth_jump_m: must be > 0, got " << depth_jump_m);
  VOXMOCAP_CHECK(nonneg(depth_jump_per_m2), "segment.depth_jump_per_m2: must be >= 0, got " << depth_jump_per_m2);
  VOXMOCAP_CHECK(min_component_px >= 1, "segment.min_component_px: must be >= 1, got " << min_component_px);
  VOXMOCAP_CHECK(nonneg(match_radius_m) && match_radius_m > 0,
                 "segment.match_radius_m: must be > 0, got " << match_radius_m);
  VOXMOCAP_CHECK(max_persons >= 1 && max_persons <= kMaxPersonLabel,
                 "segment.max_persons: must be in 1.." << kMaxPersonLabel << ", got " << max_persons);
  VOXMOCAP_CHECK(no_surface_margin_px >= 0 && no_surface_margin_px <= 100,
                 "segment.no_surface_margin_px: must be in 0..100, got " << no_surface_margin_px);
}

namespace {

// What the mask's pixel test reads of the sensor and the config, in the order it reads it.
struct MaskTest {
  double margin_m, margin_per_m2;
  // A reading within this many mm of a background that read is never nearer than it by the
  // margin (the margin is at least margin_m): eight such pixels are passed over at once.
  // 0 turns the shortcut off.
  int surely_background_mm;
  double r[3][3], t[3];  // world_from_camera
  double lo[3], hi[3];   // the working volume
};

MaskTest MaskTestOf(const Sensor& sensor, const SegmentConfig& c) {
  MaskTest m;
  m.margin_m = c.margin_m;
  m.margin_per_m2 = c.margin_per_m2;
  // One millimetre short of margin_m: the doubles' rounding cannot reach across it.
  m.surely_background_mm = static_cast<int>(std::min(std::floor(c.margin_m * 1000.0) - 1.0, 60000.0));
  if (m.surely_background_mm < 1) m.surely_background_mm = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m.r[i][j] = sensor.world_from_camera(i, j);
    m.t[i] = sensor.world_from_camera(i, 3);
    m.lo[i] = c.volume_min_m[i];
    m.hi[i] = c.volume_max_m[i];
  }
  return m;
}

// The pixel test: a reading nearer than the background by the margin (any reading where the
// background never read), whose world point lies in the working volume. x_over_z and
// y_over_z are the pixel's normalised camera coordinates. The vector path below evaluates
// the same double expressions in the same order, so both give the same mask.
inline bool IsForeground(const MaskTest& m, uint16_t d, uint16_t bg, double x_over_z, double y_over_z) {
  if (d == 0) return false;
  const double z = d * 1e-3;
  if (bg != 0 && z > bg * 1e-3 - (m.margin_m + m.margin_per_m2 * z * z)) return false;
  const double x = x_over_z * z, y = y_over_z * z;
  for (int i = 0; i < 3; ++i) {
    const double p = ((m.r[i][0] * x + m.r[i][1] * y) + m.r[i][2] * z) + m.t[i];
    if (p < m.lo[i] || p > m.hi[i]) return false;
  }
  return true;
}

// Four pixels of a row at once (pinhole sensors): mask bytes for cols col .. col + 3.
__attribute__((target("avx"))) void FourForeground(const MaskTest& m, const uint16_t* d, const uint16_t* bg,
                                                   const double* x_over_z, double y_over_z, uint8_t* out) {
  const __m256d scale = _mm256_set1_pd(1e-3);
  const __m128i d16 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(d));
  const __m128i bg16 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(bg));
  const __m256d dz = _mm256_cvtepi32_pd(_mm_cvtepu16_epi32(d16));
  const __m256d bgd = _mm256_cvtepi32_pd(_mm_cvtepu16_epi32(bg16));
  const __m256d zero = _mm256_setzero_pd();
  const __m256d z = _mm256_mul_pd(dz, scale);
  const __m256d margin =
      _mm256_add_pd(_mm256_set1_pd(m.margin_m), _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(m.margin_per_m2), z), z));
  const __m256d behind = _mm256_cmp_pd(z, _mm256_sub_pd(_mm256_mul_pd(bgd, scale), margin), _CMP_GT_OQ);
  __m256d ok = _mm256_cmp_pd(dz, zero, _CMP_NEQ_OQ);
  ok = _mm256_andnot_pd(_mm256_and_pd(_mm256_cmp_pd(bgd, zero, _CMP_NEQ_OQ), behind), ok);
  // Most pixels read the background: nothing to project.
  if (_mm256_movemask_pd(ok) == 0) {
    std::memset(out, 0, 4);
    return;
  }
  const __m256d x = _mm256_mul_pd(_mm256_loadu_pd(x_over_z), z);
  const __m256d y = _mm256_mul_pd(_mm256_set1_pd(y_over_z), z);
  for (int i = 0; i < 3; ++i) {
    const __m256d p = _mm256_add_pd(
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(m.r[i][0]), x), _mm256_mul_pd(_mm256_set1_pd(m.r[i][1]), y)),
                      _mm256_mul_pd(_mm256_set1_pd(m.r[i][2]), z)),
        _mm256_set1_pd(m.t[i]));
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(p, _mm256_set1_pd(m.lo[i]), _CMP_GE_OQ));
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(p, _mm256_set1_pd(m.hi[i]), _CMP_LE_OQ));
  }
  const unsigned bits = static_cast<unsigned>(_mm256_movemask_pd(ok));
  // Lane k's bit to byte k.
  const uint32_t bytes = (bits & 1u) | ((bits & 2u) << 7) | ((bits & 4u) << 14) | ((bits & 8u) << 21);
  std::memcpy(out, &bytes, 4);
}

bool HasAvx() {
  static const bool has = __builtin_cpu_supports("avx");
  return has;
}

std::vector<uint8_t> Mask(const Sensor& sensor, const DepthView& depth, const DepthView& background,
                          const SegmentConfig& c, bool vector_path) {
  CheckImageSize(sensor, depth.width, depth.height, "segment depth");
  CheckImageSize(sensor, background.width, background.height, "segment background");
  const Intrinsics& k = sensor.intrinsics;
  const bool distorted = k.HasDistortion();
  const MaskTest m = MaskTestOf(sensor, c);
  const int w = depth.width;
  std::vector<uint8_t> mask(static_cast<size_t>(w) * depth.height, 0);
  // Raw pointers: a byte stored through the vector would make the compiler reload the views'.
  uint8_t* out = mask.data();
  const uint16_t* depth_mm = depth.data;
  const uint16_t* background_mm = background.data;
  // A pinhole sensor's normalised x depends on the column only.
  std::vector<double> x_over_z(w);
  for (int col = 0; col < w; ++col) x_over_z[col] = (col - k.cx) / k.fx;
  const bool four = vector_path && !distorted && HasAvx();
  for (int row = 0; row < depth.height; ++row) {
    const size_t base = static_cast<size_t>(row) * w;
    const double y_over_z = (row - k.cy) / k.fy;
    int col = 0;
    if (four) {
      const __m128i near = _mm_set1_epi16(static_cast<int16_t>(m.surely_background_mm));
      const __m128i zero = _mm_setzero_si128();
      for (; col + 8 <= w; col += 8) {
        const __m128i d = _mm_loadu_si128(reinterpret_cast<const __m128i*>(depth_mm + base + col));
        const __m128i bg = _mm_loadu_si128(reinterpret_cast<const __m128i*>(background_mm + base + col));
        // Not foreground: no reading, or a background that read with this reading within
        // surely_background_mm in front of it (or behind it: the difference saturates at 0).
        const __m128i closer = _mm_subs_epu16(bg, d);
        const __m128i near_bg = _mm_andnot_si128(_mm_cmpeq_epi16(bg, zero),
                                                 _mm_cmpeq_epi16(_mm_subs_epu16(closer, near), zero));
        const __m128i background_pixel = _mm_or_si128(_mm_cmpeq_epi16(d, zero), near_bg);
        if (m.surely_background_mm > 0 && _mm_movemask_epi8(background_pixel) == 0xFFFF) continue;  // mask is 0
        FourForeground(m, depth_mm + base + col, background_mm + base + col, &x_over_z[col], y_over_z, out + base + col);
        FourForeground(m, depth_mm + base + col + 4, background_mm + base + col + 4, &x_over_z[col + 4], y_over_z,
                       out + base + col + 4);
      }
    }
    for (; col < w; ++col) {
      const size_t i = base + col;
      if (distorted) {
        const Eigen::Vector2d xy = k.Unproject(col, row);
        out[i] = IsForeground(m, depth_mm[i], background_mm[i], xy.x(), xy.y());
      } else {
        out[i] = IsForeground(m, depth_mm[i], background_mm[i], x_over_z[col], y_over_z);
      }
    }
  }
  return mask;
}

}  // namespace

std::vector<uint8_t> ForegroundMask(const Sensor& sensor, const DepthView& depth,
                                    const DepthView& background, const SegmentConfig& c) {
  return Mask(sensor, depth, background, c, true);
}

namespace segment_detail {

std::vector<uint8_t> ForegroundMaskOnePixelAtATime(const Sensor& sensor, const DepthView& depth,
                                                   const DepthView& background, const SegmentConfig& c) {
  return Mask(sensor, depth, background, c, false);
}

}  // namespace segment_detail

std::vector<Component> ForegroundPieces(const Sensor& sensor, const DepthView& depth, std::vector<uint8_t> mask,
                                        const SegmentConfig& c, std::vector<std::vector<int32_t>>* pixels) {
  c.Validate();
  CheckImageSize(sensor, depth.width, depth.height, "segment depth");
  const int w = depth.width, h = depth.height;
  VOXMOCAP_CHECK(mask.size() == static_cast<size_t>(w) * h, "segment: mask size does not match the image");
  if (c.open_radius_px > 0) {
    cv::Mat m(h, w, CV_8U, mask.data());
    const int size = 2 * c.open_radius_px + 1;
    cv::morphologyEx(m, m, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {size, size}));
  }
  // The mask doubles as the record of what is taken: a pixel is cleared when a fill takes
  // it and marked kDropped when its piece is dropped (too small), so that a later fill may
  // still take it, as from a label image of dropped pieces reset to 0. No fill starts on a
  // dropped pixel: a fill takes everything reachable from its pixels (the depth test makes
  // reachability one-way, but a fill follows every way out), and later fills only take
  // pixels away, so a fill from inside a dropped piece would reach a part of it and be
  // dropped again; restarting from each of its pixels in turn cost up to 3x the pixels.
  constexpr uint8_t kDropped = 2;
  for (uint8_t& m : mask) m = m != 0;  // any nonzero byte is foreground
  uint8_t* free_fg = mask.data();
  pixels->clear();
  std::vector<Component> kept;
  // The fill's pixels with their column and row, so that no neighbour, centroid or box
  // needs a division.
  struct Pixel {
    int32_t index, col, row;
  };
  std::vector<Pixel> stack, members;
  const int32_t last_row_start = (h - 1) * w;
  for (int start = 0; start < w * h; ++start) {
    // Most of an image is not foreground: eight mask bytes are skipped at once.
    if (start % 8 == 0 && start + 8 <= w * h) {
      uint64_t word;
      std::memcpy(&word, free_fg + start, 8);
      if (word == 0) {
        start += 7;
        continue;
      }
    }
    if (free_fg[start] != 1) continue;  // taken, dropped, or not foreground
    members.clear();
    stack.assign(1, Pixel{start, start % w, start / w});
    free_fg[start] = 0;
    while (!stack.empty()) {
      const Pixel p = stack.back();
      stack.pop_back();
      const int32_t i = p.index;
      members.push_back(p);
      const int di = depth.data[i];
      const double z = di * 1e-3;
      const int jump_mm = static_cast<int>(1000.0 * (c.depth_jump_m + c.depth_jump_per_m2 * z * z));
      // Left, right, up, down: the order the fill has always taken them in.
      const Pixel neighbours[4] = {
          {i - 1, p.col - 1, p.row}, {i + 1, p.col + 1, p.row}, {i - w, p.col, p.row - 1}, {i + w, p.col, p.row + 1}};
      const bool inside[4] = {p.col > 0, p.col + 1 < w, i >= w, i < last_row_start};
      for (int k = 0; k < 4; ++k) {
        const int32_t j = neighbours[k].index;
        if (!inside[k] || !free_fg[j]) continue;
        if (std::abs(static_cast<int>(depth.data[j]) - di) > jump_mm) continue;
        free_fg[j] = 0;
        stack.push_back(neighbours[k]);
      }
    }
    if (static_cast<int>(members.size()) < c.min_component_px) {
      for (const Pixel& m : members) free_fg[m.index] = kDropped;
      continue;
    }
    Component comp;
    comp.id = static_cast<int>(kept.size()) + 1;
    comp.num_pixels = static_cast<int>(members.size());
    comp.col_lo = comp.row_lo = std::max(w, h);
    std::vector<int32_t> indices;
    indices.reserve(members.size());
    for (const Pixel& m : members) {
      comp.centroid_m += BackProjectPixel(sensor, m.col, m.row, depth.data[m.index]);
      indices.push_back(m.index);
      comp.col_lo = std::min(comp.col_lo, m.col), comp.col_hi = std::max(comp.col_hi, m.col);
      comp.row_lo = std::min(comp.row_lo, m.row), comp.row_hi = std::max(comp.row_hi, m.row);
    }
    comp.centroid_m /= comp.num_pixels;
    kept.push_back(comp);
    pixels->push_back(std::move(indices));
  }
  return kept;
}

std::vector<Component> ForegroundComponents(const Sensor& sensor, const DepthView& depth,
                                            std::vector<uint8_t> mask, const SegmentConfig& c,
                                            std::vector<int32_t>* labels) {
  std::vector<std::vector<int32_t>> pixels;
  std::vector<Component> kept = ForegroundPieces(sensor, depth, std::move(mask), c, &pixels);
  labels->assign(static_cast<size_t>(depth.width) * depth.height, 0);
  for (size_t k = 0; k < kept.size(); ++k) {
    for (const int32_t i : pixels[k]) (*labels)[i] = kept[k].id;
  }
  return kept;
}

}  // namespace voxmocap
