#include "voxmocap/segment/background_model.h"

#include <algorithm>
#include <cmath>

#include "voxmocap/core/check.h"

namespace voxmocap {

BackgroundModel::BackgroundModel(int width, int height) : width_(width), height_(height) {
  VOXMOCAP_CHECK(width > 0 && height > 0 && width <= 16384 && height <= 16384,
                 "BackgroundModel: image size must be positive, got " << width << "x" << height);
}

void BackgroundModel::Add(const DepthView& frame) {
  VOXMOCAP_CHECK(frame.data != nullptr, "BackgroundModel.add: empty frame");
  VOXMOCAP_CHECK(frame.width == width_ && frame.height == height_,
                 "BackgroundModel.add: frame is " << frame.width << "x" << frame.height << ", the model is "
                                                  << width_ << "x" << height_);
  VOXMOCAP_CHECK(num_frames_ < kMaxFrames, "BackgroundModel.add: at most " << kMaxFrames << " frames");
  const size_t pixels = static_cast<size_t>(width_) * height_;
  samples_.insert(samples_.end(), frame.data, frame.data + pixels);
  ++num_frames_;
  finalized_ = false;
}

void BackgroundModel::Finalize(double min_valid_fraction) {
  VOXMOCAP_CHECK(num_frames_ > 0, "BackgroundModel.finalize: no background frames were added");
  VOXMOCAP_CHECK(std::isfinite(min_valid_fraction) && min_valid_fraction > 0 && min_valid_fraction <= 1,
                 "BackgroundModel.finalize: min_valid_fraction must be in (0, 1], got " << min_valid_fraction);
  const size_t pixels = static_cast<size_t>(width_) * height_;
  background_mm_.assign(pixels, 0);
  const int min_valid = std::max(1, static_cast<int>(std::ceil(min_valid_fraction * num_frames_)));
#pragma omp parallel
  {
    std::vector<uint16_t> readings;
    readings.reserve(num_frames_);
#pragma omp for schedule(static)
    for (int64_t i = 0; i < static_cast<int64_t>(pixels); ++i) {
      readings.clear();
      for (int f = 0; f < num_frames_; ++f) {
        const uint16_t d = samples_[static_cast<size_t>(f) * pixels + i];
        if (d != 0) readings.push_back(d);
      }
      if (static_cast<int>(readings.size()) < min_valid) continue;
      auto mid = readings.begin() + readings.size() / 2;
      std::nth_element(readings.begin(), mid, readings.end());
      background_mm_[i] = *mid;
    }
  }
  finalized_ = true;
}

}  // namespace voxmocap
