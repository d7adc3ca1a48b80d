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
    // The vector kernel exists for the padded layouts; without AVX-512 it is the scalar one.
    for (bool vector_kernel : {false, true}) {
      if (vector_kernel && layout == GridLayout::kDirect) continue;
      for (int threads : {1, 2}) all.push_back({threads, layout, vector_kernel});
    }
  }
  return all;
}

inline std::string Describe(const PredictOptions& o) {
  std::ostringstream s;
  s << "layout " << static_cast<int>(o.layout) << (o.vector_kernel ? ", vector" : ", scalar") << " kernel"
    << (o.vector_kernel && !VectorKernelAvailable() ? " (not on this CPU: scalar)" : "") << ", " << o.num_threads
    << " threads";
  return s.str();
}

}  // namespace voxmocap::forest
