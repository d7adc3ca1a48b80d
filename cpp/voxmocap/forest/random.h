// The forest's random numbers: SplitMix64 and unbiased bounded integers, written out here so
// that a seed gives the same draws with every compiler and standard library (the
// std:: distributions are implementation-defined), and so that a node's draws depend only
// on (seed, tree, node), never on which thread trains it.
#pragma once

#include <cstdint>

namespace voxmocap::forest {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}

  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  // Uniform in [0, n), n >= 1, without modulo bias (Lemire's multiply-and-reject).
  uint64_t Below(uint64_t n) {
    uint64_t x = Next();
    __uint128_t m = static_cast<__uint128_t>(x) * n;
    uint64_t low = static_cast<uint64_t>(m);
    if (low < n) {
      const uint64_t threshold = (0 - n) % n;
      while (low < threshold) {
        x = Next();
        m = static_cast<__uint128_t>(x) * n;
        low = static_cast<uint64_t>(m);
      }
    }
    return static_cast<uint64_t>(m >> 64);
  }

  // Uniform in [0, 1), 53 bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

  // Uniform integer in [lo, hi].
  int64_t Between(int64_t lo, int64_t hi) { return lo + static_cast<int64_t>(Below(static_cast<uint64_t>(hi - lo) + 1)); }

 private:
  uint64_t state_;
};

// A seed for a sub-stream (tree t, node i, frame f ...) of `seed`.
inline uint64_t MixSeed(uint64_t seed, uint64_t stream) {
  SplitMix64 r(seed ^ (stream * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull));
  r.Next();
  return r.Next();
}

// Knuth's selection sampling (Algorithm S): picks k of n positions, each k-subset equally
// likely, and calls take(i) in increasing order of i, so the chosen samples keep their
// memory order.
template <class Take>
void SelectionSample(uint64_t n, uint64_t k, SplitMix64& rng, Take&& take) {
  uint64_t chosen = 0;
  for (uint64_t i = 0; i < n && chosen < k; ++i) {
    if (rng.Below(n - i) < k - chosen) {
      take(i);
      ++chosen;
    }
  }
}

}  // namespace voxmocap::forest
