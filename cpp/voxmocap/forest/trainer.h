// Forest training: one trainer for every feature kind.
//
// A feature kind is a class that the trainer is instantiated with: VoxelFeatureKind
// (voxel_feature.h) and PixelFeatureKind, the depth-pixel feature of Shotton et al.
// (pixel_feature.h). It owns the
// sample set and provides:
//   static constexpr int  kNumBins;        // <= 256 small bins a candidate maps a sample to
//   static constexpr int  kParamsPerNode;  // floats a split node stores for the feature
//   static constexpr bool kCategorical;    // bins are categories: subset tests apply
//                                          // (needs kNumBins <= 32); otherwise ordered bins,
//                                          // threshold tests only (a continuous feature bins
//                                          // its value against the candidate's thresholds)
//   using Candidate = ...;                 // one random feature (offsets, thresholds ...)
//   size_t NumSamples() const; const uint8_t* Labels() const;
//   Candidate Draw(SplitMix64&) const;     // a fresh random candidate
//   void Evaluate(const Candidate&, const uint32_t* ids, size_t n, uint8_t* bins) const;
//   static uint8_t TestOf(const Candidate&, TestFamily);  // the Node::test a split records
//   categorical:  void WriteParams(const Candidate&, float* params) const;
//   ordered:      void WriteParams(const Candidate&, int tau, float* params) const;
//                                          // (stores the threshold that "bin < tau" stands for)
//
// Organisation, so that 10^7 samples fit a small machine: breadth-first, one level of the
// tree at a time. A node's samples are a contiguous range of one id array (uint32 each),
// stably partitioned when the node splits, so memory is the samples plus two id arrays. A
// node chooses its split on a random subset of at most max_split_samples of its samples:
// each of num_candidates fresh candidates bins the subset into a (bin, class) histogram,
// then the best test of the family is found on it (split_search.h); the winner then routes
// all of the node's samples. Parallel over the nodes of a level when there are many, over a
// node's candidates when there are few; every random draw comes from a stream seeded by
// (seed, tree, node), and the best candidate is the first of the highest gain, so the result
// does not depend on the thread count.
#pragma once

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "voxmocap/core/threads.h"
#include "voxmocap/forest/forest.h"
#include "voxmocap/forest/pixel_feature.h"
#include "voxmocap/forest/random.h"
#include "voxmocap/forest/split_search.h"
#include "voxmocap/forest/voxel_feature.h"

namespace voxmocap::forest {

struct TrainProgress {
  int tree = 0;  // 0-based
  int num_trees = 0;
  int depth = 0;                  // the level just finished
  int64_t level_nodes = 0;        // nodes at that level
  int64_t level_samples = 0;      // samples that reached it
  int64_t tree_nodes = 0;         // nodes of the tree so far
  double elapsed_s = 0;           // since training started
  double fraction = 0;            // rough share of the training done (trees done + this one's levels)
  std::string message;            // the log line
};
using ProgressFn = std::function<void(const TrainProgress&)>;

// Trains a forest on the voxel feature. Validates the config and the frames first
// (std::invalid_argument). `progress` is called from the calling thread, once per tree level.
Forest TrainVoxelForest(const std::vector<VoxelTrainingFrame>& frames, const TrainConfig& config,
                        const ProgressFn& progress = {});

// Trains a forest on the depth-pixel feature with the same trainer. The shared parameters
// are config's (window_vox and voxel_size_m are not used; the test family is always the
// threshold: the bins are ordered); subsample_fraction draws each tree's share of every
// image's pixels. The model records both configurations.
Forest TrainPixelForest(const std::vector<PixelTrainingImage>& images, const TrainConfig& config,
                        const PixelFeatureConfig& pixel_config, const ProgressFn& progress = {});

namespace detail {

inline int ThreadCount(int requested) { return ResolveThreads(requested, "num_threads"); }

// Runs body(i) for i in [0, n) on `threads` threads (dynamic schedule) and rethrows the
// first exception after the loop: an exception must not leave an OpenMP region.
template <class Body>
void ParallelFor(int64_t n, int threads, int64_t chunk, Body&& body) {
  if (threads <= 1 || n <= 1) {
    for (int64_t i = 0; i < n; ++i) body(i);
    return;
  }
  std::exception_ptr error;
#pragma omp parallel for num_threads(threads) schedule(dynamic, chunk)
  for (int64_t i = 0; i < n; ++i) {
    try {
      body(i);
    } catch (...) {
#pragma omp critical(voxmocap_forest_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

// A node never chooses its split on fewer samples than this because of the level budget:
// below it the choice becomes noise (27 classes, 32 bins).
constexpr uint32_t kMinSplitSubset = 64;

template <class Kind>
class TreeTrainer {
 public:
  static_assert(Kind::kNumBins >= 2 && Kind::kNumBins <= 256, "a feature kind has 2..256 bins");
  static_assert(!Kind::kCategorical || Kind::kNumBins <= 32, "subset tests need at most 32 bins");

  TreeTrainer(const Kind& kind, const TrainConfig& config, uint64_t tree_seed)
      : kind_(kind),
        config_(config),
        tree_seed_(tree_seed),
        threads_(ThreadCount(config.num_threads)),
        xlogx_(static_cast<uint32_t>(config.max_split_samples)) {}

  // level_done(depth, level_nodes, level_samples, tree_nodes) after each level.
  Tree Train(const std::function<void(int, int64_t, int64_t, int64_t)>& level_done) {
    const uint32_t n = static_cast<uint32_t>(kind_.NumSamples());
    ids_.resize(n);
    for (uint32_t i = 0; i < n; ++i) ids_[i] = i;
    scratch_ids_.resize(n);
    Tree tree;
    tree.nodes.emplace_back();
    tree.params.assign(Kind::kParamsPerNode, 0.0f);
    std::vector<Item> frontier{{0, 0, n}};
    for (int depth = 0; !frontier.empty(); ++depth) {
      std::vector<Outcome> out(frontier.size());
      int64_t level_samples = 0;
      for (const Item& it : frontier) level_samples += it.end - it.begin;
      // Many nodes: one node per task. Few: each node's candidates shared between threads.
      const bool by_node = threads_ > 1 && frontier.size() >= static_cast<size_t>(4 * threads_);
      const double budget_share = LevelBudgetShare(level_samples);
      if (by_node) {
        ParallelFor(static_cast<int64_t>(frontier.size()), threads_, 1,
                    [&](int64_t i) { out[i] = ProcessNode(frontier[i], depth, 1, budget_share); });
      } else {
        for (size_t i = 0; i < frontier.size(); ++i) out[i] = ProcessNode(frontier[i], depth, threads_, budget_share);
      }
      // Children get consecutive indices in frontier order: breadth-first, left then right.
      std::vector<Item> next;
      for (size_t i = 0; i < frontier.size(); ++i) {
        const Item& it = frontier[i];
        Outcome& o = out[i];
        Node& node = tree.nodes[it.node];
        if (o.split) {
          const int32_t left = static_cast<int32_t>(tree.nodes.size());
          node.left = left;
          node.left_bins = o.left_bins;
          node.test = o.test;
          std::copy(o.params.begin(), o.params.end(), tree.params.begin() + static_cast<size_t>(it.node) * Kind::kParamsPerNode);
          tree.nodes.emplace_back();
          tree.nodes.emplace_back();
          tree.params.resize(tree.nodes.size() * Kind::kParamsPerNode, 0.0f);
          next.push_back({left, it.begin, o.mid});
          next.push_back({left + 1, o.mid, it.end});
        } else {
          node.leaf = static_cast<int32_t>(tree.leaf_posteriors.size() / config_.num_classes);
          tree.leaf_posteriors.insert(tree.leaf_posteriors.end(), o.posterior.begin(), o.posterior.end());
        }
      }
      if (level_done) level_done(depth, static_cast<int64_t>(frontier.size()), level_samples,
                                 static_cast<int64_t>(tree.nodes.size()));
      frontier.swap(next);
    }
    return tree;
  }

 private:
  struct Item {
    int32_t node;
    uint32_t begin, end;  // the node's samples: ids_[begin, end)
  };
  struct Outcome {
    bool split = false;
    uint32_t mid = 0;  // ids_[begin, mid) go left
    uint32_t left_bins = 0;
    uint8_t test = 0;  // Node::test
    std::vector<float> params;
    std::vector<float> posterior;  // leaf: normalised histogram
  };

  Outcome Leaf(const std::vector<uint32_t>& counts, uint32_t n) const {
    Outcome o;
    o.posterior.resize(config_.num_classes);
    for (int c = 0; c < config_.num_classes; ++c) o.posterior[c] = static_cast<float>(counts[c]) / static_cast<float>(n);
    return o;
  }

  // The share of its samples a node of this level may choose its split on (1 = all, as far
  // as max_split_samples allows).
  double LevelBudgetShare(int64_t level_samples) const {
    const int64_t budget = config_.level_split_samples;
    if (budget <= 0 || level_samples <= budget) return 1.0;
    return static_cast<double>(budget) / static_cast<double>(level_samples);
  }

  // The size of the subset a node of n samples chooses its split on.
  uint32_t SplitSubsetSize(uint32_t n, double budget_share) const {
    uint32_t s = std::min<uint32_t>(n, static_cast<uint32_t>(config_.max_split_samples));
    if (budget_share < 1.0) {
      const auto share = static_cast<uint32_t>(std::ceil(budget_share * n));
      s = std::min(s, std::max(share, kMinSplitSubset));
    }
    return std::min(s, n);
  }

  Outcome ProcessNode(const Item& it, int depth, int threads, double budget_share) {
    const uint32_t n = it.end - it.begin;
    const uint8_t* labels = kind_.Labels();
    uint32_t* ids = ids_.data() + it.begin;
    const int C = config_.num_classes;
    std::vector<uint32_t> counts(C, 0);
    for (uint32_t k = 0; k < n; ++k) ++counts[labels[ids[k]]];
    int num_present = 0;
    for (int c = 0; c < C; ++c) num_present += counts[c] > 0;
    const uint32_t min_leaf = static_cast<uint32_t>(config_.min_samples_leaf);
    if (depth >= config_.max_depth || n < 2 * min_leaf || num_present <= 1) return Leaf(counts, n);

    SplitMix64 rng(MixSeed(tree_seed_, static_cast<uint64_t>(it.node)));
    // The split is chosen on a random subset: at most max_split_samples, and the node's share
    // of the level's budget.
    const uint32_t s_max = SplitSubsetSize(n, budget_share);
    std::vector<uint32_t> subset_storage;
    const uint32_t* subset = ids;
    uint32_t n_sub = n;
    if (n > s_max) {
      subset_storage.reserve(s_max);
      SelectionSample(n, s_max, rng, [&](uint64_t k) { subset_storage.push_back(ids[k]); });
      subset = subset_storage.data();
      n_sub = s_max;
    }
    // Classes compacted to those present, so that histograms of small nodes stay small.
    std::vector<int> compact(C, -1);
    int num_cls = 0;
    for (int c = 0; c < C; ++c) {
      if (counts[c] > 0) compact[c] = num_cls++;
    }
    std::vector<uint8_t> sub_cls(n_sub);
    std::vector<uint32_t> sub_parent(num_cls, 0);
    for (uint32_t k = 0; k < n_sub; ++k) {
      sub_cls[k] = static_cast<uint8_t>(compact[labels[subset[k]]]);
      ++sub_parent[sub_cls[k]];
    }
    // min_samples_leaf, scaled to the subset.
    const uint32_t min_count =
        std::max<uint32_t>(1, static_cast<uint32_t>(static_cast<uint64_t>(min_leaf) * n_sub / n));

    const int K = config_.num_candidates;
    std::vector<typename Kind::Candidate> candidates(K);
    for (int k = 0; k < K; ++k) candidates[k] = kind_.Draw(rng);
    std::vector<SplitChoice> choices(K);
    constexpr int B = Kind::kNumBins;
    auto score = [&](int64_t k, std::vector<uint8_t>& bins, std::vector<uint32_t>& hist) {
      kind_.Evaluate(candidates[k], subset, n_sub, bins.data());
      std::fill(hist.begin(), hist.begin() + B * num_cls, 0u);
      for (uint32_t j = 0; j < n_sub; ++j) ++hist[bins[j] * num_cls + sub_cls[j]];
      choices[k] = BestSplit(hist.data(), B, num_cls, sub_parent.data(), n_sub, config_.test_family, min_count, xlogx_);
    };
    if (threads > 1) {
      std::vector<std::vector<uint8_t>> bins(threads, std::vector<uint8_t>(n_sub));
      std::vector<std::vector<uint32_t>> hist(threads, std::vector<uint32_t>(B * num_cls));
      ParallelFor(K, threads, 4, [&](int64_t k) {
        const int t = omp_get_thread_num();
        score(k, bins[t], hist[t]);
      });
    } else {
      std::vector<uint8_t> bins(n_sub);
      std::vector<uint32_t> hist(B * num_cls);
      for (int k = 0; k < K; ++k) score(k, bins, hist);
    }
    int best = -1;
    for (int k = 0; k < K; ++k) {
      if (choices[k].valid && (best < 0 || choices[k].gain_nats > choices[best].gain_nats)) best = k;
    }
    if (best < 0 || choices[best].gain_nats < config_.min_gain_nats) return Leaf(counts, n);

    // Route every sample of the node; a stable partition keeps memory order in the children.
    const SplitChoice& choice = choices[best];
    std::vector<uint8_t> bins(n);
    constexpr int64_t kChunk = 1 << 14;
    const int64_t chunks = (static_cast<int64_t>(n) + kChunk - 1) / kChunk;
    ParallelFor(chunks, threads, 1, [&](int64_t c) {
      const int64_t lo = c * kChunk, hi = std::min<int64_t>(n, lo + kChunk);
      kind_.Evaluate(candidates[best], ids + lo, static_cast<size_t>(hi - lo), bins.data() + lo);
    });
    uint32_t* scratch = scratch_ids_.data() + it.begin;
    uint32_t n_left = 0;
    for (uint32_t k = 0; k < n; ++k) n_left += GoesLeft(choice, bins[k]);
    if (n_left < min_leaf || n - n_left < min_leaf) return Leaf(counts, n);
    uint32_t l = 0, r = n_left;
    for (uint32_t k = 0; k < n; ++k) scratch[GoesLeft(choice, bins[k]) ? l++ : r++] = ids[k];
    std::copy(scratch, scratch + n, ids);

    Outcome o;
    o.split = true;
    o.mid = it.begin + n_left;
    o.test = Kind::TestOf(candidates[best], choice.family);
    o.left_bins = choice.left_bins;
    o.params.resize(Kind::kParamsPerNode);
    if constexpr (Kind::kCategorical) {
      kind_.WriteParams(candidates[best], o.params.data());
    } else {
      kind_.WriteParams(candidates[best], choice.tau, o.params.data());
    }
    return o;
  }

  static bool GoesLeft(const SplitChoice& c, uint8_t bin) {
    if (Kind::kCategorical) return (c.left_bins >> bin) & 1u;
    return bin < c.tau;
  }

  const Kind& kind_;
  const TrainConfig& config_;
  uint64_t tree_seed_;
  int threads_;
  XLogX xlogx_;
  std::vector<uint32_t> ids_, scratch_ids_;
};

}  // namespace detail

}  // namespace voxmocap::forest
