// The model file (model_io.h). The input is the payload: the target writes the header with
// the right size and checksum around it, so that the fuzzer explores the parser, not the
// CRC. A model that loads must compile and predict without reading out of bounds.
#include <cstring>
#include <vector>

#include "fuzz_common.h"
#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/pixel_predict.h"
#include "voxmocap/forest/predict.h"

using namespace voxmocap::forest;

namespace {

void Use(const Forest& f) {
  if (f.feature_kind == FeatureKind::kVoxelOccupancy5) {
    const VoxelForestPredictor predictor(f);
    std::vector<uint8_t> grid(6 * 5 * 7);
    for (size_t i = 0; i < grid.size(); ++i) grid[i] = (i * 7919) % 3 == 0;
    OccupancyView view{grid.data(), Eigen::Vector3i(6, 5, 7)};
    view.has_reference = true;
    view.reference_vox = Eigen::Vector3i(3, 2, 1);
    const std::vector<int32_t> idx{0, 0, 0, 5, 4, 6, 2, 3, 1, 3, 2, 1};
    std::vector<float> post(4 * f.num_classes);
    std::vector<uint8_t> labels(4);
    for (GridLayout layout : {GridLayout::kAuto, GridLayout::kPaddedBytes, GridLayout::kDirect}) {
      predictor.Predict(view, idx.data(), 4, post.data(), labels.data(), {1, layout, true});
    }
    PredictVoxelsReference(f, view, idx.data(), 4, post.data(), labels.data());
  } else {
    const PixelForestPredictor predictor(f);
    std::vector<uint16_t> depth(16 * 12, 1500);
    std::vector<uint8_t> mask(16 * 12, 1);
    const PixelImageView image{depth.data(), mask.data(), 16, 12};
    const std::vector<int32_t> px{0, 0, 15, 11, 7, 5};
    std::vector<float> post(3 * f.num_classes);
    std::vector<uint8_t> labels(3);
    predictor.Predict(image, px.data(), 3, post.data(), labels.data(), 1);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> file(24 + size);
  std::memcpy(file.data(), kForestMagic, 8);
  const uint32_t version = kForestFormatVersion, crc = Crc32(data, size);
  const uint64_t payload = size;
  std::memcpy(file.data() + 8, &version, 4);
  std::memcpy(file.data() + 12, &payload, 8);
  std::memcpy(file.data() + 20, &crc, 4);
  if (size) std::memcpy(file.data() + 24, data, size);
  VOXMOCAP_FUZZ_BORDER({
    const Forest f = DeserializeForest(file.data(), file.size());
    Use(f);
    // What loads saves to the same bytes.
    if (SerializeForest(f) != file) __builtin_trap();
  });
  return 0;
}
