// Depth frames: uint16 millimetres per pixel, 0 = no reading (the OpenNI2 convention).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/rig.h"

namespace voxmocap {

// A non-owning, row-major, contiguous view of a depth image: kernels take this so that
// numpy arrays reach them without a copy.
struct DepthView {
  const uint16_t* data = nullptr;
  int width = 0;
  int height = 0;
  uint16_t at(int col, int row) const { return data[static_cast<size_t>(row) * width + col]; }
};

// The label of a pixel that reads nothing where the empty scene never read either, away
// from every person: nothing lies within the sensor's range along that ray (a far wall),
// so it is evidence of free space, unlike a hole in a surface.
constexpr uint8_t kNoSurfaceLabel = 255;
// Person labels are 1..kMaxPersonLabel.
constexpr int kMaxPersonLabel = 254;

// A non-owning view of a per-pixel label image (0 = background, k = person k,
// kNoSurfaceLabel = free space beyond range).
struct LabelView {
  const uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  uint8_t at(int col, int row) const { return data[static_cast<size_t>(row) * width + col]; }
};

struct DepthFrame {
  std::string sensor;
  int64_t timestamp_us = 0;
  int width = 0;
  int height = 0;
  std::vector<uint16_t> depth_mm;  // row-major, width * height

  DepthView view() const { return {depth_mm.data(), width, height}; }
  void Validate() const;
  // JSON form: header fields plus the pixels as base64 of little-endian uint16.
  std::string ToJson() const;
  static DepthFrame FromJson(const std::string& text);
};

// World point of pixel (col, row) at depth `depth_mm` seen by `sensor` (distortion undone).
Eigen::Vector3d BackProjectPixel(const Sensor& sensor, double col, double row, double depth_mm);

// World points (metres) of the valid pixels of `depth`; when `labels` is given, only of
// the pixels whose label equals `label`. Row-major order, so the result is deterministic.
std::vector<Eigen::Vector3f> BackProject(const Sensor& sensor, const DepthView& depth,
                                         const LabelView* labels = nullptr, int label = 0);

// The smallest box holding the points BackProject would return from rows [row_begin, row_end)
// (the same floats), grown into *lo and *hi, without keeping the points: the carver needs only
// a person's extent. Returns how many points there were.
int64_t GrowBackProjectedBox(const Sensor& sensor, const DepthView& depth, const LabelView* labels, int label,
                             int row_begin, int row_end, Eigen::Vector3f* lo, Eigen::Vector3f* hi);

// Throws std::invalid_argument unless the view matches the sensor's image size.
void CheckImageSize(const Sensor& sensor, int width, int height, const std::string& what);

}  // namespace voxmocap
