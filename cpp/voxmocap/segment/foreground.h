// Foreground segmentation per sensor: pixels nearer than the background, inside the
// working volume, cleaned up, split into connected pieces that respect depth jumps.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/depth_frame.h"
#include "voxmocap/segment/background_model.h"

namespace voxmocap {

struct SegmentConfig {
  // A pixel is foreground when it reads nearer than the background by more than
  // margin_m + margin_per_m2 * depth^2 (structured-light noise grows as depth^2).
  double margin_m = 0.03;
  double margin_per_m2 = 0.005;
  // The working volume, a world-space box; what lies outside is never foreground.
  Eigen::Vector3d volume_min_m{-2.5, -2.5, -0.10};
  Eigen::Vector3d volume_max_m{2.5, 2.5, 2.50};
  // Morphological opening radius (pixels) that removes speckle; 0 disables it.
  int open_radius_px = 1;
  // Neighbouring pixels belong to one piece when their depths differ by less than
  // depth_jump_m + depth_jump_per_m2 * depth^2.
  double depth_jump_m = 0.04;
  double depth_jump_per_m2 = 0.01;
  // Pieces smaller than this are noise.
  int min_component_px = 150;
  // Pieces from any sensor whose world centroids lie within this horizontal distance of
  // one another are one person (single linkage).
  double match_radius_m = 0.5;
  int max_persons = 16;
  // A pixel that reads nothing, where the background never read either, is labelled
  // kNoSurfaceLabel (free space beyond range) unless a person's pixel lies within this
  // many pixels: a hole next to a person is more likely a dropout on the person.
  int no_surface_margin_px = 8;

  void Validate() const;
};

// Raw foreground mask (1 = foreground) of one depth image against its background. Four
// pixels at once where the CPU has AVX and the sensor is a pinhole, with the same result.
std::vector<uint8_t> ForegroundMask(const Sensor& sensor, const DepthView& depth,
                                    const DepthView& background, const SegmentConfig& config);

namespace segment_detail {
// The same mask one pixel at a time: what the four-pixel path is tested against.
std::vector<uint8_t> ForegroundMaskOnePixelAtATime(const Sensor& sensor, const DepthView& depth,
                                                   const DepthView& background, const SegmentConfig& config);
}  // namespace segment_detail

struct Component {
  int id = 0;                                        // 1-based within its image
  int num_pixels = 0;
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();  // world centroid of its pixels
  int col_lo = 0, col_hi = -1, row_lo = 0, row_hi = -1;  // its pixels' bounding box, inclusive
};

// Opens the mask and labels its connected pieces (4-neighbourhood, broken at depth jumps);
// pieces under min_component_px are dropped. `labels` gets 0 or the piece id per pixel.
std::vector<Component> ForegroundComponents(const Sensor& sensor, const DepthView& depth,
                                            std::vector<uint8_t> mask, const SegmentConfig& config,
                                            std::vector<int32_t>* labels);

// The same pieces, each with its pixels listed (row * width + col) instead of a label image:
// (*pixels)[id - 1] holds piece id's. What segmentation paints from, without a pass over
// the whole image.
std::vector<Component> ForegroundPieces(const Sensor& sensor, const DepthView& depth, std::vector<uint8_t> mask,
                                        const SegmentConfig& config, std::vector<std::vector<int32_t>>* pixels);

}  // namespace voxmocap
