// The model file: one binary file, little-endian.
//
//   offset  size  field
//   0       8     magic "VXMFORST"
//   8       4     format version (kForestFormatVersion)
//   12      8     payload size in bytes (the file is exactly 24 + this)
//   20      4     CRC-32 (IEEE) of the payload
//   24      ...   payload:
//     u32 feature kind, i32 window_vox, f64 voxel_size_m, i32 num_classes, i32 num_bins,
//     i32 params_per_node, [depth-pixel kind only: f64 pixel_max_offset_px_m, f64 pixel_background_m],
//     str part table JSON, str training config JSON, str provenance JSON,
//     u32 num_trees, then per tree: u32 num_nodes, u32 num_leaves,
//       num_nodes x (i32 left, i32 leaf, u32 left_bins, u8 test, params_per_node x f32),
//       num_leaves x num_classes x f32 posteriors.
//   (str = u32 length + bytes.)
//
// The depth-pixel kind (FeatureKind 2) added its two fields without a version bump: a voxel
// model's bytes are those of format version 1 exactly, and a reader that predates the pixel
// kind refuses kind 2 as an unknown feature kind.
//
// The checksum catches a flipped byte; the loader still checks every count against the
// bytes left before allocating, and the whole model with Forest::Validate, so that a file
// with a valid checksum but foreign contents cannot make inference read out of bounds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "voxmocap/forest/forest.h"

namespace voxmocap::forest {

constexpr uint32_t kForestFormatVersion = 1;
constexpr char kForestMagic[8] = {'V', 'X', 'M', 'F', 'O', 'R', 'S', 'T'};

// A model file beyond this is not one (the largest models are a few hundred MB).
constexpr size_t kMaxForestFileBytes = size_t{4} << 30;

uint32_t Crc32(const uint8_t* data, size_t size);

// Validates the forest first (std::invalid_argument).
std::vector<uint8_t> SerializeForest(const Forest& forest);
// Throws std::invalid_argument for anything that is not a valid model of this format:
// foreign magic, other version, truncated or overlong, checksum mismatch, bad contents.
Forest DeserializeForest(const uint8_t* data, size_t size);

// I/O failures throw std::runtime_error; contents as DeserializeForest.
void SaveForest(const Forest& forest, const std::string& path);
Forest LoadForest(const std::string& path);

}  // namespace voxmocap::forest
