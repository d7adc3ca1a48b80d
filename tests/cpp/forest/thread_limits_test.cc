// Thread counts are bounded (kMaxThreads) before OpenMP sees them: predict with 100000
// threads overflowed the stack inside the OpenMP runtime (SIGSEGV) before it was refused.
#include <gtest/gtest.h>

#include "voxmocap/core/threads.h"
#include "voxmocap/forest/pixel_predict.h"
#include "voxmocap/forest/predict.h"
#include "voxmocap/forest/synthetic.h"
#include "voxmocap/forest/trainer.h"

namespace voxmocap::forest {
namespace {

TEST(ThreadLimits, TrainingAndPredictionRefuseAbsurdThreadCounts) {
  const SyntheticScene scene = MakeBoxScene(3);
  const VoxelTrainingFrame frame{{scene.occupancy.data(), scene.size_vox}, scene.indices.data(),
                                 scene.labels.data(), scene.NumOccupied()};
  TrainConfig c;
  c.num_trees = 1;
  c.max_depth = 4;
  c.num_candidates = 5;
  c.subsample_fraction = 0.05;
  c.num_classes = 12;
  for (int threads : {100000, kMaxThreads + 1, -3}) {
    c.num_threads = threads;
    EXPECT_THROW(c.Validate(), std::invalid_argument) << threads;
    EXPECT_THROW(TrainVoxelForest({frame}, c), std::invalid_argument) << threads;
  }
  c.num_threads = 2;
  const Forest f = TrainVoxelForest({frame}, c);
  const VoxelForestPredictor predictor(f);
  const int64_t n = scene.NumOccupied();
  std::vector<uint8_t> labels(n);
  const OccupancyView view{scene.occupancy.data(), scene.size_vox};
  for (int threads : {100000, kMaxThreads + 1, -1}) {
    for (GridLayout layout : {GridLayout::kAuto, GridLayout::kDirect}) {
      EXPECT_THROW(predictor.Predict(view, scene.indices.data(), n, nullptr, labels.data(), {threads, layout, true}),
                   std::invalid_argument)
          << threads;
    }
    EXPECT_THROW(predictor.Predict(view, scene.indices.data(), 0, nullptr, labels.data(), {threads}),
                 std::invalid_argument);
  }
  EXPECT_NO_THROW(predictor.Predict(view, scene.indices.data(), n, nullptr, labels.data(), {kMaxThreads}));
  EXPECT_EQ(ResolveThreads(0, "t"), std::min(std::max(1, omp_get_max_threads()), kMaxThreads));
}

}  // namespace
}  // namespace voxmocap::forest
