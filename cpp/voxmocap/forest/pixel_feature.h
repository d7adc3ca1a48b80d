// The depth-pixel feature of Shotton et al. (CVPR 2011), the single-sensor baseline's:
//
//   f(x; u, v) = d(x + u / d(x)) - d(x + v / d(x))
//
// on the foreground depth image of one sensor: d(p) is the depth (metres, along the optical
// axis) of pixel p when p lies on the image and on the person, and the large constant
// background_m otherwise (off the image, background, another person, no reading). Offsets u,
// v are in pixel metres, so that u / d(x) pixels is the same world offset u / f metres at any
// depth: the feature is depth-invariant. A probe lands on the nearest pixel (floor(. + 0.5)).
//
// For training (trainer.h) the continuous value is binned: each candidate carries 31 ordered
// thresholds, uniform in [-s, +s] for a scale s drawn log-uniformly per candidate, and a
// sample's bin is the number of thresholds <= f (0..31). The trainer's threshold test
// "bin < tau" is then "f < threshold[tau - 1]", which is what the split node stores.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "voxmocap/forest/forest.h"
#include "voxmocap/forest/random.h"

namespace voxmocap::forest {

// One sensor's image as the feature reads it: depth (uint16 mm, 0 = no reading) and a mask
// (non-zero = the person's pixel), both row-major width * height. Views: nothing is copied.
struct PixelImageView {
  const uint16_t* depth_mm = nullptr;
  const uint8_t* mask = nullptr;
  int width = 0;
  int height = 0;

  bool Foreground(int col, int row) const {
    if (static_cast<unsigned>(col) >= static_cast<unsigned>(width) ||
        static_cast<unsigned>(row) >= static_cast<unsigned>(height)) {
      return false;
    }
    const size_t i = static_cast<size_t>(row) * width + col;
    return mask[i] != 0 && depth_mm[i] != 0;
  }
  // Throws std::invalid_argument for null pointers or a non-positive size.
  void Validate(const char* what) const;
};

// Depth of a reading in metres, the one conversion both inference paths use.
inline float DepthMetres(uint16_t depth_mm) { return static_cast<float>(depth_mm) * 0.001f; }

// The probe's pixel coordinate: x + offset / d, to the nearest pixel.
inline int ProbeCoord(int x, float offset_px_m, float depth_m) {
  return x + static_cast<int>(std::floor(offset_px_m / depth_m + 0.5f));
}

// d(p) of the definition.
inline float ProbeDepth(const PixelImageView& im, int col, int row, float background_m) {
  return im.Foreground(col, row) ? DepthMetres(im.depth_mm[static_cast<size_t>(row) * im.width + col]) : background_m;
}

// The feature's definition at a foreground pixel (col, row); p = (ux, uy, vx, vy).
inline float PixelFeature(const PixelImageView& im, int col, int row, const float* p, float background_m) {
  const float d = DepthMetres(im.depth_mm[static_cast<size_t>(row) * im.width + col]);
  const float a = ProbeDepth(im, ProbeCoord(col, p[0], d), ProbeCoord(row, p[1], d), background_m);
  const float b = ProbeDepth(im, ProbeCoord(col, p[2], d), ProbeCoord(row, p[3], d), background_m);
  return a - b;
}

// The pixel feature's training parameters (the shared ones are TrainConfig's).
struct PixelFeatureConfig {
  double max_offset_px_m = 200.0;   // per component; 200 px m = 35 cm at fx = 570 px
  double background_m = 10.0;       // what background and off-image probes read
  double min_threshold_scale_m = 0.02;  // candidate thresholds span [-s, s], s log-uniform in
  double max_threshold_scale_m = 1.0;   // [min, max]
  double unary_probability = 0.25;  // share of candidates with v = 0 (f = d(x + u/d) - d(x))

  void Validate() const;
  std::string ToJson() const;
};

// One training image: the view and the person's pixels to learn from ((N, 2) int32 (col, row),
// each a foreground pixel) with their part labels (N uint8). Views.
struct PixelTrainingImage {
  PixelImageView image;
  const int32_t* pixels = nullptr;
  const uint8_t* labels = nullptr;
  int64_t num_pixels = 0;
};

// Throws std::invalid_argument naming the image and pixel: empty list, bad view, a pixel
// that is not foreground, a label >= num_classes.
void ValidatePixelImages(const std::vector<PixelTrainingImage>& images, int num_classes);

// The depth-pixel feature as the trainer sees a feature kind (trainer.h).
class PixelFeatureKind {
 public:
  static constexpr FeatureKind kKind = FeatureKind::kDepthPixel;
  static constexpr int kNumBins = kPixelNumBins;
  static constexpr int kParamsPerNode = kPixelParamsPerNode;
  static constexpr bool kCategorical = false;  // ordered bins: threshold tests
  static constexpr int kNumThresholds = kNumBins - 1;

  struct Candidate {
    std::array<float, 4> offsets;  // ux, uy, vx, vy (pixel metres)
    std::array<float, kNumThresholds> thresholds;  // ascending (metres)
  };

  PixelFeatureKind(const std::vector<PixelTrainingImage>& images, const PixelFeatureConfig& config)
      : images_(images), config_(config), background_m_(static_cast<float>(config.background_m)) {}

  // Draws round(fraction * N_i) pixels of each image i (at least one), in image order.
  void BuildSamples(double fraction, uint64_t seed);
  size_t NumSamples() const { return samples_.size(); }
  const uint8_t* Labels() const { return labels_.data(); }

  Candidate Draw(SplitMix64& rng) const;

  // bins[k] = number of the candidate's thresholds <= f(sample ids[k]).
  void Evaluate(const Candidate& c, const uint32_t* ids, size_t n, uint8_t* bins) const;
  static uint8_t TestOf(const Candidate&, TestFamily family) { return static_cast<uint8_t>(family); }

  // The split node's parameters: the offsets and the chosen threshold (bin < tau goes left).
  void WriteParams(const Candidate& c, int tau, float* params) const {
    for (int k = 0; k < 4; ++k) params[k] = c.offsets[k];
    params[4] = c.thresholds[std::min(std::max(tau, 1), kNumThresholds) - 1];
  }

 private:
  struct Sample {
    uint32_t image;
    int32_t col, row;
  };
  const std::vector<PixelTrainingImage>& images_;
  PixelFeatureConfig config_;
  float background_m_;
  std::vector<Sample> samples_;
  std::vector<uint8_t> labels_;
};

}  // namespace voxmocap::forest
