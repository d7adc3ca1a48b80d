#include "voxmocap/forest/pixel_predict.h"

#include <omp.h>

#include <algorithm>
#include <exception>

#include "voxmocap/core/check.h"
#include "voxmocap/core/threads.h"

namespace voxmocap::forest {

void CheckPixelInputs(const PixelImageView& image, const int32_t* pixels, int64_t n) {
  image.Validate("predict");
  VOXMOCAP_CHECK(n >= 0, "predict: negative pixel count " << n);
  VOXMOCAP_CHECK(n == 0 || pixels != nullptr, "predict: no pixels");
  for (int64_t i = 0; i < n; ++i) {
    const int32_t c = pixels[2 * i], r = pixels[2 * i + 1];
    VOXMOCAP_CHECK(image.Foreground(c, r), "predict: pixel " << i << " (" << c << ", " << r
                                                             << ") is off the image or not a foreground pixel");
  }
}

namespace {

// Averages the trees' rows (summed in tree order, as the reference does) and takes the argmax.
inline void Finish(const float* sum, int C, float num_trees, float* out, uint8_t* label) {
  int best = 0;
  for (int c = 0; c < C; ++c) {
    out[c] = sum[c] / num_trees;
    if (out[c] > out[best]) best = c;
  }
  *label = static_cast<uint8_t>(best);
}

}  // namespace

void PredictPixelsReference(const Forest& forest, const PixelImageView& image, const int32_t* pixels, int64_t n,
                            float* posteriors, uint8_t* labels) {
  forest.Validate();
  VOXMOCAP_CHECK(forest.feature_kind == FeatureKind::kDepthPixel, "predict: not a depth-pixel forest");
  CheckPixelInputs(image, pixels, n);
  const int C = forest.num_classes;
  const int P = forest.params_per_node;
  const float background = static_cast<float>(forest.pixel_background_m);
  std::vector<float> sum(C);
  for (int64_t i = 0; i < n; ++i) {
    const int col = pixels[2 * i], row = pixels[2 * i + 1];
    std::fill(sum.begin(), sum.end(), 0.0f);
    for (const Tree& tree : forest.trees) {
      int32_t node = 0;
      while (tree.nodes[node].leaf < 0) {
        const float* p = &tree.params[static_cast<size_t>(node) * P];
        const float f = PixelFeature(image, col, row, p, background);
        node = f < p[4] ? tree.nodes[node].left : tree.nodes[node].left + 1;
      }
      const float* r = &tree.leaf_posteriors[static_cast<size_t>(tree.nodes[node].leaf) * C];
      for (int c = 0; c < C; ++c) sum[c] += r[c];
    }
    Finish(sum.data(), C, static_cast<float>(forest.trees.size()), posteriors + i * C, labels + i);
  }
}

PixelForestPredictor::PixelForestPredictor(const Forest& forest) {
  forest.Validate();
  VOXMOCAP_CHECK(forest.feature_kind == FeatureKind::kDepthPixel, "predictor: not a depth-pixel forest");
  num_classes_ = forest.num_classes;
  background_m_ = static_cast<float>(forest.pixel_background_m);
  const int P = forest.params_per_node;
  int32_t leaf_base = 0;
  for (const Tree& tree : forest.trees) {
    const int32_t base = static_cast<int32_t>(nodes_.size());
    roots_.push_back(base);
    for (size_t i = 0; i < tree.nodes.size(); ++i) {
      const Node& n = tree.nodes[i];
      FastNode f{};
      if (n.leaf >= 0) {
        f.is_leaf = 1;
        f.next = leaf_base + n.leaf;
      } else {
        for (int k = 0; k < 4; ++k) f.p[k] = tree.params[i * P + k];
        f.threshold = tree.params[i * P + 4];
        f.next = base + n.left;
      }
      nodes_.push_back(f);
    }
    leaf_posteriors_.insert(leaf_posteriors_.end(), tree.leaf_posteriors.begin(), tree.leaf_posteriors.end());
    leaf_base += static_cast<int32_t>(tree.NumLeaves(num_classes_));
  }
}

void PixelForestPredictor::Predict(const PixelImageView& image, const int32_t* pixels, int64_t n, float* posteriors,
                                   uint8_t* labels, int num_threads) const {
  CheckPixelInputs(image, pixels, n);
  if (n == 0) return;
  const int W = image.width, H = image.height;
  const int threads = ResolveThreads(num_threads, "predict: num_threads");
  // d(p) of the definition, once per call.
  std::vector<float> plane(static_cast<size_t>(W) * H);
  const int64_t total = static_cast<int64_t>(W) * H;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int64_t i = 0; i < total; ++i) {
    plane[i] = (image.mask[i] != 0 && image.depth_mm[i] != 0) ? DepthMetres(image.depth_mm[i]) : background_m_;
  }
  const float* d_of = plane.data();
  const float background = background_m_;
  auto probe = [&](int col, int row) {
    const bool inside = (static_cast<unsigned>(col) < static_cast<unsigned>(W)) &
                        (static_cast<unsigned>(row) < static_cast<unsigned>(H));
    return inside ? d_of[static_cast<size_t>(row) * W + col] : background;
  };
  const int C = num_classes_;
  const float num_trees = static_cast<float>(roots_.size());
  const FastNode* nodes = nodes_.data();
  const float* leaves = leaf_posteriors_.data();
#pragma omp parallel num_threads(threads)
  {
    std::vector<float> sum(C);
#pragma omp for schedule(dynamic, 256)
    for (int64_t i = 0; i < n; ++i) {
      const int col = pixels[2 * i], row = pixels[2 * i + 1];
      const float d = d_of[static_cast<size_t>(row) * W + col];
      std::fill(sum.begin(), sum.end(), 0.0f);
      for (const int32_t root : roots_) {
        const FastNode* node = nodes + root;
        while (!node->is_leaf) {
          const float a = probe(ProbeCoord(col, node->p[0], d), ProbeCoord(row, node->p[1], d));
          const float b = probe(ProbeCoord(col, node->p[2], d), ProbeCoord(row, node->p[3], d));
          node = nodes + node->next + ((a - b) < node->threshold ? 0 : 1);
        }
        const float* r = leaves + static_cast<size_t>(node->next) * C;
        for (int c = 0; c < C; ++c) sum[c] += r[c];
      }
      Finish(sum.data(), C, num_trees, posteriors + i * C, labels + i);
    }
  }
}

}  // namespace voxmocap::forest
