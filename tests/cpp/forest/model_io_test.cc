// The model file: bit-for-bit round trips, and a loader that refuses every flipped byte and
// every cut, and survives corrupted contents that carry a valid checksum.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>

#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/predict.h"
#include "voxmocap/forest/synthetic.h"
#include "voxmocap/forest/trainer.h"

namespace voxmocap::forest {
namespace {

Forest SmallModel() {
  static const SyntheticScene s = MakeBoxScene(3);
  std::vector<VoxelTrainingFrame> frames{{{s.occupancy.data(), s.size_vox}, s.indices.data(), s.labels.data(),
                                          s.NumOccupied()}};
  TrainConfig c;
  c.num_trees = 2;
  c.max_depth = 3;
  c.num_candidates = 10;
  c.num_classes = kBoxSceneClasses;
  c.window_vox = 20;
  Forest f = TrainVoxelForest(frames, c);
  f.provenance_json = R"({"data":"box scene 3"})";
  return f;
}

TEST(ForestModelFile, RoundTripsBitForBit) {
  const Forest f = SmallModel();
  const std::vector<uint8_t> bytes = SerializeForest(f);
  const Forest g = DeserializeForest(bytes.data(), bytes.size());
  EXPECT_EQ(SerializeForest(g), bytes);
  EXPECT_EQ(g.provenance_json, f.provenance_json);
  EXPECT_EQ(g.training_config_json, f.training_config_json);
  EXPECT_EQ(g.part_table_json, BodyTablesToJson());
  const std::string path = ::testing::TempDir() + "/forest_roundtrip.forest";
  SaveForest(f, path);
  EXPECT_EQ(SerializeForest(LoadForest(path)), bytes);
  std::remove(path.c_str());
}

TEST(ForestModelFile, EveryFlippedByteIsRefused) {
  const std::vector<uint8_t> bytes = SerializeForest(SmallModel());
  for (size_t i = 0; i < bytes.size(); ++i) {
    for (uint8_t mask : {uint8_t{0x01}, uint8_t{0x80}}) {
      std::vector<uint8_t> b = bytes;
      b[i] ^= mask;
      EXPECT_THROW(DeserializeForest(b.data(), b.size()), std::invalid_argument) << "byte " << i;
    }
  }
}

TEST(ForestModelFile, EveryCutIsRefused) {
  const std::vector<uint8_t> bytes = SerializeForest(SmallModel());
  for (size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_THROW(DeserializeForest(bytes.data(), n), std::invalid_argument) << "cut at " << n;
  }
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_THROW(DeserializeForest(longer.data(), longer.size()), std::invalid_argument);
}

// Corruption behind a recomputed checksum: what a foreign writer could produce. The
// loader must throw or return a model that validates and predicts like its reference.
TEST(ForestModelFile, CorruptContentsWithAValidChecksumNeverCrash) {
  const std::vector<uint8_t> bytes = SerializeForest(SmallModel());
  const SyntheticScene s = MakeBoxScene(4);
  const OccupancyView g{s.occupancy.data(), s.size_vox};
  SplitMix64 rng(5);
  int accepted = 0;
  constexpr size_t kHeader = 24;
  for (int trial = 0; trial < 1000; ++trial) {
    std::vector<uint8_t> b = bytes;
    const int flips = 1 + static_cast<int>(rng.Below(4));
    for (int k = 0; k < flips; ++k) {
      b[kHeader + rng.Below(b.size() - kHeader)] = static_cast<uint8_t>(rng.Next());
    }
    const uint32_t crc = Crc32(b.data() + kHeader, b.size() - kHeader);
    for (int k = 0; k < 4; ++k) b[20 + k] = static_cast<uint8_t>(crc >> (8 * k));
    try {
      const Forest f = DeserializeForest(b.data(), b.size());
      ++accepted;
      f.Validate();
      const int64_t n = 500;
      std::vector<float> post(n * f.num_classes), ref(n * f.num_classes);
      std::vector<uint8_t> labels(n), ref_labels(n);
      VoxelForestPredictor(f).Predict(g, s.indices.data(), n, post.data(), labels.data());
      PredictVoxelsReference(f, g, s.indices.data(), n, ref.data(), ref_labels.data());
      EXPECT_EQ(labels, ref_labels);
    } catch (const std::invalid_argument&) {
    }
  }
  std::printf("corrupt payloads with valid checksums accepted as (valid) models: %d of 1000\n", accepted);
}

TEST(ForestModelFile, ForeignFilesGetClearMessages) {
  const std::vector<uint8_t> bytes = SerializeForest(SmallModel());
  auto message = [](std::vector<uint8_t> b) {
    try {
      DeserializeForest(b.data(), b.size());
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::vector<uint8_t> png{0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 0};
  EXPECT_NE(message(png).find("magic"), std::string::npos);
  std::vector<uint8_t> v2 = bytes;
  v2[8] = 2;
  EXPECT_NE(message(v2).find("format version 2"), std::string::npos);
  std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + bytes.size() / 2);
  EXPECT_NE(message(cut).find("truncated"), std::string::npos);
  std::vector<uint8_t> flipped = bytes;
  ASSERT_GT(flipped.size(), 100u);
  flipped.at(flipped.size() - 3) ^= 0x10;
  EXPECT_NE(message(flipped).find("checksum"), std::string::npos);
  EXPECT_THROW(LoadForest("/nonexistent/dir/model.forest"), std::runtime_error);
  const std::string empty = ::testing::TempDir() + "/forest_empty.forest";
  { std::ofstream(empty, std::ios::binary); }
  EXPECT_THROW(LoadForest(empty), std::invalid_argument);
  std::remove(empty.c_str());
}

TEST(ForestModelFile, SaveRefusesAnInvalidModel) {
  Forest f = SmallModel();
  f.provenance_json = "not json";
  EXPECT_THROW(SerializeForest(f), std::invalid_argument);
  f = SmallModel();
  f.trees[0].leaf_posteriors[0] = 2.0f;
  EXPECT_THROW(SerializeForest(f), std::invalid_argument);
  EXPECT_THROW(SaveForest(SmallModel(), "/nonexistent/dir/model.forest"), std::runtime_error);
}

}  // namespace
}  // namespace voxmocap::forest
