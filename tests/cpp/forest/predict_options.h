// Every way to run the fast predictor (layout x kernel x threads), for the tests that hold
// each of them to the reference.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "voxmocap/forest/predict.h"

namespace voxmocap::forest {

inline std::vector<PredictOptions> EveryPredictOption() {
  std::vector<PredictOptions> all;
  for (GridLayout layout : {GridLayout::kBitPacked, GridLayout::kPaddedBytes, GridLayout::kDirect, GridLayout::kAuto}) {
    // The vector kernels exist for the padded layouts; one the CPU lacks falls back to the
    // next it has (the scalar kernel at the end).
    for (int threads : {1, 2}) all.push_back({threads, layout, false});
    if (layout == GridLayout::kDirect) continue;
    for (VectorIsa isa : {VectorIsa::kAvx2, VectorIsa::kAvx512, VectorIsa::kBest}) {
      for (int threads : {1, 2}) all.push_back({threads, layout, true, isa});
    }
  }
  return all;
}

inline std::string Describe(const PredictOptions& o) {
  std::ostringstream s;
  static const char* const kIsa[] = {"best", "AVX2", "AVX-512"};
  s << "layout " << static_cast<int>(o.layout)
    << (o.vector_kernel ? std::string(", vector kernel ") + kIsa[static_cast<int>(o.vector_isa)] : ", scalar kernel")
    << (o.vector_kernel && !VectorKernelAvailable() ? " (not on this CPU: scalar)" : "") << ", " << o.num_threads
    << " threads";
  return s.str();
}

}  // namespace voxmocap::forest
