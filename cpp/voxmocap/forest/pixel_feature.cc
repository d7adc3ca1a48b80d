#include "voxmocap/forest/pixel_feature.h"

#include <algorithm>
#include <limits>

#include <nlohmann/json.hpp>

#include "voxmocap/core/check.h"

namespace voxmocap::forest {

void PixelImageView::Validate(const char* what) const {
  VOXMOCAP_CHECK(depth_mm != nullptr && mask != nullptr, what << ": no depth or mask data");
  VOXMOCAP_CHECK(width > 0 && height > 0 && width <= (1 << 16) && height <= (1 << 16),
                 what << ": image size " << width << "x" << height << " is not valid");
}

void PixelFeatureConfig::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(max_offset_px_m) && max_offset_px_m > 0 && max_offset_px_m <= kMaxPixelOffsetPxM,
                 "pixel: max_offset_px_m must be in (0, " << kMaxPixelOffsetPxM << "], got " << max_offset_px_m);
  VOXMOCAP_CHECK(std::isfinite(background_m) && background_m > 0 && background_m <= 1000,
                 "pixel: background_m must be in (0, 1000], got " << background_m);
  VOXMOCAP_CHECK(std::isfinite(min_threshold_scale_m) && min_threshold_scale_m > 0 &&
                     std::isfinite(max_threshold_scale_m) && max_threshold_scale_m >= min_threshold_scale_m,
                 "pixel: threshold scales must satisfy 0 < min <= max, got " << min_threshold_scale_m << ", "
                                                                             << max_threshold_scale_m);
  VOXMOCAP_CHECK(unary_probability >= 0 && unary_probability <= 1,
                 "pixel: unary_probability must be in [0, 1], got " << unary_probability);
}

std::string PixelFeatureConfig::ToJson() const {
  nlohmann::ordered_json j;
  j["max_offset_px_m"] = max_offset_px_m;
  j["background_m"] = background_m;
  j["min_threshold_scale_m"] = min_threshold_scale_m;
  j["max_threshold_scale_m"] = max_threshold_scale_m;
  j["unary_probability"] = unary_probability;
  return j.dump();
}

void ValidatePixelImages(const std::vector<PixelTrainingImage>& images, int num_classes) {
  VOXMOCAP_CHECK(!images.empty(), "train: no training images");
  VOXMOCAP_CHECK(images.size() < std::numeric_limits<uint32_t>::max(), "train: too many images");
  for (size_t f = 0; f < images.size(); ++f) {
    const PixelTrainingImage& im = images[f];
    const std::string what = "images[" + std::to_string(f) + "]";
    im.image.Validate(what.c_str());
    VOXMOCAP_CHECK(im.num_pixels >= 1 && im.pixels != nullptr && im.labels != nullptr,
                   what << ": no training pixels");
    for (int64_t i = 0; i < im.num_pixels; ++i) {
      const int32_t c = im.pixels[2 * i], r = im.pixels[2 * i + 1];
      VOXMOCAP_CHECK(im.image.Foreground(c, r), what << ": pixel " << i << " (" << c << ", " << r
                                                     << ") is off the image or not a foreground pixel");
      VOXMOCAP_CHECK(im.labels[i] < num_classes, what << ": pixel " << i << " has label " << int{im.labels[i]}
                                                      << ", expected < " << num_classes);
    }
  }
}

void PixelFeatureKind::BuildSamples(double fraction, uint64_t seed) {
  samples_.clear();
  labels_.clear();
  uint64_t total = 0;
  for (const auto& im : images_) {
    total += static_cast<uint64_t>(std::max<int64_t>(1, std::llround(fraction * im.num_pixels)));
  }
  VOXMOCAP_CHECK(total < std::numeric_limits<uint32_t>::max(),
                 "train: " << total << " training samples, more than 2^32 - 1");
  samples_.reserve(total);
  labels_.reserve(total);
  for (size_t f = 0; f < images_.size(); ++f) {
    const PixelTrainingImage& im = images_[f];
    const int64_t k = std::min<int64_t>(im.num_pixels, std::max<int64_t>(1, std::llround(fraction * im.num_pixels)));
    SplitMix64 rng(MixSeed(seed, f));
    SelectionSample(static_cast<uint64_t>(im.num_pixels), static_cast<uint64_t>(k), rng, [&](uint64_t i) {
      samples_.push_back({static_cast<uint32_t>(f), im.pixels[2 * i], im.pixels[2 * i + 1]});
      labels_.push_back(im.labels[i]);
    });
  }
}

namespace {
// Uniform in [0, 1) from 53 random bits: the same on every platform.
double Unit(SplitMix64& rng) { return static_cast<double>(rng.Next() >> 11) * (1.0 / 9007199254740992.0); }
}  // namespace

PixelFeatureKind::Candidate PixelFeatureKind::Draw(SplitMix64& rng) const {
  Candidate c;
  const double m = config_.max_offset_px_m;
  for (auto& o : c.offsets) o = static_cast<float>((2 * Unit(rng) - 1) * m);
  if (Unit(rng) < config_.unary_probability) c.offsets[2] = c.offsets[3] = 0.0f;
  const double lo = std::log(config_.min_threshold_scale_m), hi = std::log(config_.max_threshold_scale_m);
  const double s = std::exp(lo + (hi - lo) * Unit(rng));
  for (int k = 0; k < kNumThresholds; ++k) {
    c.thresholds[k] = static_cast<float>(s * (2.0 * k / (kNumThresholds - 1) - 1.0));
  }
  return c;
}

void PixelFeatureKind::Evaluate(const Candidate& c, const uint32_t* ids, size_t n, uint8_t* bins) const {
  const float* t = c.thresholds.data();
  for (size_t k = 0; k < n; ++k) {
    const Sample& s = samples_[ids[k]];
    const float f = PixelFeature(images_[s.image].image, s.col, s.row, c.offsets.data(), background_m_);
    bins[k] = static_cast<uint8_t>(std::upper_bound(t, t + kNumThresholds, f) - t);
  }
}

}  // namespace voxmocap::forest
