// Forest inference on depth pixels (the single-sensor baseline): every given foreground pixel
// through every tree, posteriors averaged.
//
// The fast predictor compiles the trees once (32-byte nodes, all trees in one array) and, per
// call, turns the image into one float plane of d(p) (the depth in metres on the person, the
// background constant elsewhere), so that a probe is one bounds check and one load instead of
// two loads and two tests. Pixels are shared between the cores. The reference reads the
// definition (pixel_feature.h) straight off the model; the fast one must agree exactly.
#pragma once

#include <cstdint>
#include <vector>

#include "voxmocap/forest/forest.h"
#include "voxmocap/forest/pixel_feature.h"

namespace voxmocap::forest {

class PixelForestPredictor {
 public:
  // Validates the forest (std::invalid_argument), which must be of the depth-pixel kind.
  explicit PixelForestPredictor(const Forest& forest);

  int num_classes() const { return num_classes_; }
  int num_trees() const { return static_cast<int>(roots_.size()); }

  // pixels: n (col, row) foreground pixels of the image (std::invalid_argument otherwise);
  // posteriors: n * num_classes floats, written; labels: n bytes, the argmax (first on ties).
  // num_threads 0 = every core; the result does not depend on it.
  void Predict(const PixelImageView& image, const int32_t* pixels, int64_t n, float* posteriors, uint8_t* labels,
               int num_threads = 0) const;

 private:
  struct FastNode {
    float p[4];       // ux, uy, vx, vy
    float threshold;  // f < threshold goes left
    int32_t next;     // split: global index of the left child (right = next + 1); leaf: global leaf row
    uint32_t is_leaf;
    uint32_t pad;
  };
  static_assert(sizeof(FastNode) == 32, "FastNode is meant to be 32 bytes");

  std::vector<FastNode> nodes_;
  std::vector<int32_t> roots_;
  std::vector<float> leaf_posteriors_;
  int num_classes_ = 0;
  float background_m_ = 0;
};

// The reference: pixel by pixel, tree by tree, the feature's definition.
void PredictPixelsReference(const Forest& forest, const PixelImageView& image, const int32_t* pixels, int64_t n,
                            float* posteriors, uint8_t* labels);

// Throws std::invalid_argument for a bad view or a pixel that is not foreground.
void CheckPixelInputs(const PixelImageView& image, const int32_t* pixels, int64_t n);

}  // namespace voxmocap::forest
