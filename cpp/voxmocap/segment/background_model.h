// Per-pixel background depth learnt from frames of the empty scene.
#pragma once

#include <cstdint>
#include <vector>

#include "voxmocap/core/depth_frame.h"

namespace voxmocap {

class BackgroundModel {
 public:
  BackgroundModel(int width, int height);

  // Adds one frame of the empty scene. Throws std::invalid_argument on a size mismatch,
  // and once kMaxFrames frames are in (a robust median needs a few dozen at most).
  void Add(const DepthView& frame);

  // The background depth of each pixel: the median of its readings, which ignores the
  // occasional flicker of structured light. A pixel that read in fewer than
  // min_valid_fraction of the frames is "unknown" (0). Throws when no frame was added.
  void Finalize(double min_valid_fraction = 0.5);

  bool finalized() const { return finalized_; }
  int num_frames() const { return num_frames_; }
  int width() const { return width_; }
  int height() const { return height_; }
  // The background (mm, 0 = unknown); valid after Finalize().
  const std::vector<uint16_t>& depth_mm() const { return background_mm_; }
  DepthView view() const { return {background_mm_.data(), width_, height_}; }

  static constexpr int kMaxFrames = 512;

 private:
  int width_, height_;
  int num_frames_ = 0;
  bool finalized_ = false;
  std::vector<uint16_t> samples_;  // frame-major: num_frames_ * width * height
  std::vector<uint16_t> background_mm_;
};

}  // namespace voxmocap
