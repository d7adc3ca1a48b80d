// Choosing a node's split from its per-(bin, class) histogram: Shannon information gain,
// the threshold family (bin < tau goes left) and the subset family (any set of bins goes
// left). Independent of the feature kind: the trainer hands it counts.
#pragma once

#include <cstdint>
#include <cmath>
#include <vector>

#include "voxmocap/forest/forest.h"

namespace voxmocap::forest::detail {

// c * ln(c) for integer counts, tabulated: the gain of a split is
// (T(parent) - T(left) - T(right)) / n with T(h) = n ln n - sum_c h_c ln h_c = n * H(h).
class XLogX {
 public:
  explicit XLogX(uint32_t max_count);
  double operator()(uint32_t c) const { return c < table_.size() ? table_[c] : Compute(c); }
  static double Compute(uint32_t c) { return c == 0 ? 0.0 : c * std::log(static_cast<double>(c)); }

 private:
  std::vector<double> table_;
};

struct SplitChoice {
  bool valid = false;
  double gain_nats = 0;     // information gain, nats per sample
  uint32_t left_bins = 0;   // categorical kinds: bins that go left
  int tau = 0;              // threshold family: bins < tau go left
  TestFamily family = TestFamily::kThreshold;
};

// hist: num_bins rows of num_classes counts (classes compacted to those present in the
// node); parent: the row sums over bins; n: their total. Both children must receive at
// least min_count. The subset family needs num_bins <= 32. Deterministic: ties go to the
// first split found.
SplitChoice BestSplit(const uint32_t* hist, int num_bins, int num_classes, const uint32_t* parent, uint32_t n,
                      TestFamily family, uint32_t min_count, const XLogX& xlogx);

}  // namespace voxmocap::forest::detail
