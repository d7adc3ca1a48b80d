#include "voxmocap/forest/split_search.h"

#include <algorithm>
#include <array>
#include <limits>

namespace voxmocap::forest::detail {

XLogX::XLogX(uint32_t max_count) {
  // Counts above the table (a split subset larger than 2^16) are computed directly.
  table_.resize(std::min<uint32_t>(max_count, 1u << 16) + 1);
  for (uint32_t c = 0; c < table_.size(); ++c) table_[c] = Compute(c);
}

namespace {

constexpr int kMaxBins = 256;
constexpr int kMaxClasses = 256;
constexpr double kInf = std::numeric_limits<double>::infinity();

// n * H(h), for the row h of length C summing to total.
inline double Term(const uint32_t* h, int C, uint32_t total, const XLogX& xlogx) {
  double s = xlogx(total);
  for (int c = 0; c < C; ++c) s -= xlogx(h[c]);
  return s;
}

// T(left) + T(parent - left): what a split leaves; smaller is better.
inline double ChildrenTerm(const uint32_t* left, uint32_t n_left, const uint32_t* parent, uint32_t n, int C,
                           const XLogX& xlogx) {
  double s = xlogx(n_left) + xlogx(n - n_left);
  for (int c = 0; c < C; ++c) s -= xlogx(left[c]) + xlogx(parent[c] - left[c]);
  return s;
}

}  // namespace

SplitChoice BestSplit(const uint32_t* hist, int B, int C, const uint32_t* parent, uint32_t n, TestFamily family,
                      uint32_t min_count, const XLogX& xlogx) {
  SplitChoice out;
  if (B < 2 || B > kMaxBins || C < 1 || C > kMaxClasses || n < 2) return out;
  min_count = std::max<uint32_t>(min_count, 1);
  const double parent_term = Term(parent, C, n, xlogx);

  std::array<uint32_t, kMaxBins> total{};
  std::array<int, kMaxBins> present{};
  int num_present = 0;
  for (int b = 0; b < B; ++b) {
    uint32_t t = 0;
    for (int c = 0; c < C; ++c) t += hist[b * C + c];
    total[b] = t;
    if (t > 0) present[num_present++] = b;
  }
  if (num_present < 2) return out;  // every sample has the same bin: nothing to split

  // Threshold family: scan tau in the bins' natural order. An empty bin does not change the
  // split, so the first tau after each non-empty bin stands for all of them.
  std::array<uint32_t, kMaxClasses> left{};
  uint32_t n_left = 0;
  double best_term = kInf;
  int best_tau = 0;
  for (int i = 0; i + 1 < num_present; ++i) {
    const int b = present[i];
    for (int c = 0; c < C; ++c) left[c] += hist[b * C + c];
    n_left += total[b];
    if (n_left < min_count || n - n_left < min_count) continue;
    const double t = ChildrenTerm(left.data(), n_left, parent, n, C, xlogx);
    if (t < best_term) {
      best_term = t;
      best_tau = b + 1;
    }
  }

  if (family == TestFamily::kThreshold || B > 32) {
    if (best_tau == 0) return out;
    out.valid = true;
    out.family = TestFamily::kThreshold;
    out.tau = best_tau;
    out.left_bins = best_tau >= 32 ? 0xFFFFFFFFu : ((1u << best_tau) - 1u);
    out.gain_nats = (parent_term - best_term) / n;
    return out;
  }

  // Subset family. The best subset of 32 categories for many classes has no closed form;
  // start from the better of two orderings' best prefix (natural order = the threshold
  // split; bins ordered by the share of the node's commonest class, which is optimal for
  // two classes) and improve by moving one bin at a time to the other side.
  uint32_t mask = 0;
  double cur = kInf;
  if (best_tau > 0) {
    mask = best_tau >= 32 ? 0xFFFFFFFFu : ((1u << best_tau) - 1u);
    cur = best_term;
  }
  {
    int top = 0;
    for (int c = 1; c < C; ++c) {
      if (parent[c] > parent[top]) top = c;
    }
    std::array<int, kMaxBins> order = present;
    std::sort(order.begin(), order.begin() + num_present, [&](int a, int b) {
      // hist[a][top] / total[a] > hist[b][top] / total[b], exactly, ties by bin.
      const uint64_t lhs = static_cast<uint64_t>(hist[a * C + top]) * total[b];
      const uint64_t rhs = static_cast<uint64_t>(hist[b * C + top]) * total[a];
      return lhs != rhs ? lhs > rhs : a < b;
    });
    left.fill(0);
    n_left = 0;
    uint32_t prefix = 0;
    for (int i = 0; i + 1 < num_present; ++i) {
      const int b = order[i];
      for (int c = 0; c < C; ++c) left[c] += hist[b * C + c];
      n_left += total[b];
      prefix |= 1u << b;
      if (n_left < min_count || n - n_left < min_count) continue;
      const double t = ChildrenTerm(left.data(), n_left, parent, n, C, xlogx);
      if (t < cur) {
        cur = t;
        mask = prefix;
      }
    }
  }
  if (cur == kInf) return out;

  // Local search: first improvement, in bin order, until a pass changes nothing.
  left.fill(0);
  n_left = 0;
  for (int i = 0; i < num_present; ++i) {
    const int b = present[i];
    if (mask & (1u << b)) {
      for (int c = 0; c < C; ++c) left[c] += hist[b * C + c];
      n_left += total[b];
    }
  }
  constexpr int kMaxPasses = 8;
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    bool improved = false;
    for (int i = 0; i < num_present; ++i) {
      const int b = present[i];
      const bool is_left = mask & (1u << b);
      const uint32_t n_new = is_left ? n_left - total[b] : n_left + total[b];
      if (n_new < min_count || n - n_new < min_count) continue;
      for (int c = 0; c < C; ++c) left[c] = is_left ? left[c] - hist[b * C + c] : left[c] + hist[b * C + c];
      const double t = ChildrenTerm(left.data(), n_new, parent, n, C, xlogx);
      if (t < cur - 1e-9) {
        cur = t;
        mask ^= 1u << b;
        n_left = n_new;
        improved = true;
      } else {
        for (int c = 0; c < C; ++c) left[c] = is_left ? left[c] + hist[b * C + c] : left[c] - hist[b * C + c];
      }
    }
    if (!improved) break;
  }
  out.valid = true;
  out.family = TestFamily::kSubset;
  out.left_bins = mask;
  out.gain_nats = (parent_term - cur) / n;
  return out;
}

}  // namespace voxmocap::forest::detail
