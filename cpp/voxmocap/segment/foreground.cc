#include "voxmocap/segment/foreground.h"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "voxmocap/core/check.h"

namespace voxmocap {

void SegmentConfig::Validate() const {
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  VOXMOCAP_CHECK(nonneg(margin_m), "segment.margin_m: must be >= 0, got " << margin_m);
  VOXMOCAP_CHECK(nonneg(margin_per_m2), "segment.margin_per_m2: must be >= 0, got " << margin_per_m2);
  VOXMOCAP_CHECK(volume_min_m.allFinite() && volume_max_m.allFinite() &&
                     (volume_min_m.array() < volume_max_m.array()).all(),
                 "segment.volume_min_m/volume_max_m: must be finite with min < max on every axis");
  VOXMOCAP_CHECK(open_radius_px >= 0 && open_radius_px <= 10,
                 "segment.open_radius_px: must be in 0..10, got " << open_radius_px);
  VOXMOCAP_CHECK(nonneg(depth_jump_m) && depth_jump_m > 0, "segment.depth_jump_m: must be > 0, got " << depth_jump_m);
  VOXMOCAP_CHECK(nonneg(depth_jump_per_m2), "segment.depth_jump_per_m2: must be >= 0, got " << depth_jump_per_m2);
  VOXMOCAP_CHECK(min_component_px >= 1, "segment.min_component_px: must be >= 1, got " << min_component_px);
  VOXMOCAP_CHECK(nonneg(match_radius_m) && match_radius_m > 0,
                 "segment.match_radius_m: must be > 0, got " << match_radius_m);
  VOXMOCAP_CHECK(max_persons >= 1 && max_persons <= kMaxPersonLabel,
                 "segment.max_persons: must be in 1.." << kMaxPersonLabel << ", got " << max_persons);
  VOXMOCAP_CHECK(no_surface_margin_px >= 0 && no_surface_margin_px <= 100,
                 "segment.no_surface_margin_px: must be in 0..100, got " << no_surface_margin_px);
}

std::vector<uint8_t> ForegroundMask(const Sensor& sensor, const DepthView& depth,
                                    const DepthView& background, const SegmentConfig& c) {
  CheckImageSize(sensor, depth.width, depth.height, "segment depth");
  CheckImageSize(sensor, background.width, background.height, "segment background");
  const Intrinsics& k = sensor.intrinsics;
  const bool distorted = k.HasDistortion();
  const Eigen::Matrix3d r = sensor.world_from_camera.block<3, 3>(0, 0);
  const Eigen::Vector3d t = sensor.world_from_camera.block<3, 1>(0, 3);
  std::vector<uint8_t> mask(static_cast<size_t>(depth.width) * depth.height, 0);
  // Raw pointers: a byte stored through the vector would make the compiler reload the views'.
  uint8_t* out = mask.data();
  const uint16_t* depth_mm = depth.data;
  const uint16_t* background_mm = background.data;
  for (int row = 0; row < depth.height; ++row) {
    for (int col = 0; col < depth.width; ++col) {
      const size_t i = static_cast<size_t>(row) * depth.width + col;
      const uint16_t d = depth_mm[i];
      if (d == 0) continue;
      const double z = d * 1e-3;
      const uint16_t bg = background_mm[i];
      // Where the background never read, any reading is new.
      if (bg != 0 && z > bg * 1e-3 - (c.margin_m + c.margin_per_m2 * z * z)) continue;
      const Eigen::Vector2d xy =
          distorted ? k.Unproject(col, row) : Eigen::Vector2d((col - k.cx) / k.fx, (row - k.cy) / k.fy);
      const Eigen::Vector3d p = r * Eigen::Vector3d(xy.x() * z, xy.y() * z, z) + t;
      if ((p.array() < c.volume_min_m.array()).any() || (p.array() > c.volume_max_m.array()).any()) continue;
      out[i] = 1;
    }
  }
  return mask;
}

std::vector<Component> ForegroundComponents(const Sensor& sensor, const DepthView& depth,
                                            std::vector<uint8_t> mask, const SegmentConfig& c,
                                            std::vector<int32_t>* labels) {
  c.Validate();
  CheckImageSize(sensor, depth.width, depth.height, "segment depth");
  const int w = depth.width, h = depth.height;
  VOXMOCAP_CHECK(mask.size() == static_cast<size_t>(w) * h, "segment: mask size does not match the image");
  if (c.open_radius_px > 0) {
    cv::Mat m(h, w, CV_8U, mask.data());
    const int size = 2 * c.open_radius_px + 1;
    cv::morphologyEx(m, m, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {size, size}));
  }
  labels->assign(static_cast<size_t>(w) * h, 0);
  std::vector<Component> kept;
  std::vector<int> stack, members;
  int next_id = 0;
  const uint8_t* in_mask = mask.data();
  for (int start = 0; start < w * h; ++start) {
    // Most of an image is not foreground: eight mask bytes are skipped at once.
    if (start % 8 == 0 && start + 8 <= w * h) {
      uint64_t word;
      std::memcpy(&word, in_mask + start, 8);
      if (word == 0) {
        start += 7;
        continue;
      }
    }
    if (!in_mask[start] || (*labels)[start] != 0) continue;
    // Flood fill from `start`; the provisional id is negative until the size is known.
    const int provisional = -(++next_id);
    members.clear();
    stack.assign(1, start);
    (*labels)[start] = provisional;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      members.push_back(i);
      const int col = i % w, row = i / w;
      const double z = depth.data[i] * 1e-3;
      const int jump_mm = static_cast<int>(1000.0 * (c.depth_jump_m + c.depth_jump_per_m2 * z * z));
      const int neighbours[4][2] = {{col - 1, row}, {col + 1, row}, {col, row - 1}, {col, row + 1}};
      for (const auto& n : neighbours) {
        if (n[0] < 0 || n[0] >= w || n[1] < 0 || n[1] >= h) continue;
        const int j = n[1] * w + n[0];
        if (!mask[j] || (*labels)[j] != 0) continue;
        if (std::abs(static_cast<int>(depth.data[j]) - static_cast<int>(depth.data[i])) > jump_mm) continue;
        (*labels)[j] = provisional;
        stack.push_back(j);
      }
    }
    if (static_cast<int>(members.size()) < c.min_component_px) {
      for (int i : members) (*labels)[i] = 0;
      continue;
    }
    Component comp;
    comp.id = static_cast<int>(kept.size()) + 1;
    comp.num_pixels = static_cast<int>(members.size());
    for (int i : members) {
      (*labels)[i] = comp.id;
      comp.centroid_m += BackProjectPixel(sensor, i % w, i / w, depth.data[i]);
    }
    comp.centroid_m /= comp.num_pixels;
    kept.push_back(comp);
  }
  // A dropped piece's pixels were reset to 0, but a pixel of a dropped piece could only
  // be reached from that piece, so no provisional id survives.
  return kept;
}

}  // namespace voxmocap
