#include "voxmocap/segment/person_matching.h"

#include <algorithm>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "voxmocap/core/check.h"

namespace voxmocap {

namespace {

// Labels kNoSurfaceLabel the pixels that read nothing now and never read in the empty
// scene, farther than margin_px from any person pixel.
void MarkNoSurface(const DepthView& depth, const DepthView& background, int margin_px, std::vector<uint8_t>* labels) {
  const int w = depth.width, h = depth.height;
  cv::Mat person(h, w, CV_8U);
  // Raw pointers and selects instead of branches: the loops below run over every pixel and
  // vectorise so (a store through the vector would make the compiler reload its data).
  uint8_t* label = labels->data();
  uint8_t* on = person.data;
  int col_lo = w, col_hi = -1, row_lo = h, row_hi = -1;
  for (int row = 0; row < h; ++row) {
    const uint8_t* l = label + static_cast<size_t>(row) * w;
    uint8_t* p = on + static_cast<size_t>(row) * w;
    uint8_t any = 0;
    for (int col = 0; col < w; ++col) {
      p[col] = l[col] != 0 ? 255 : 0;
      any |= l[col];
    }
    if (any == 0) continue;
    int first = 0, last = w - 1;
    while (l[first] == 0) ++first;
    while (l[last] == 0) --last;
    col_lo = std::min(col_lo, first), col_hi = std::max(col_hi, last);
    row_lo = std::min(row_lo, row), row_hi = row;
  }
  if (margin_px > 0 && col_hi >= 0) {
    // Only the people's box, grown by the margin, can change: the dilation (a wide ellipse,
    // the costliest step of segmentation over a whole image) runs on that part alone.
    const cv::Rect box(cv::Point(std::max(0, col_lo - margin_px), std::max(0, row_lo - margin_px)),
                       cv::Point(std::min(w, col_hi + margin_px + 1), std::min(h, row_hi + margin_px + 1)));
    cv::Mat region = person(box).clone();
    const int size = 2 * margin_px + 1;
    cv::dilate(region, region, cv::getStructuringElement(cv::MORPH_ELLIPSE, {size, size}));
    region.copyTo(person(box));
  }
  const uint16_t* d = depth.data;
  const uint16_t* b = background.data;
  for (int i = 0; i < w * h; ++i) {
    label[i] = ((d[i] | b[i]) == 0) & (on[i] == 0) ? kNoSurfaceLabel : label[i];
  }
}

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}
}  // namespace

Segmentation SegmentFrameSet(const Rig& rig, const std::vector<DepthView>& depths,
                             const std::vector<DepthView>& backgrounds, const SegmentConfig& config) {
  rig.Validate();
  config.Validate();
  const int num_sensors = static_cast<int>(rig.sensors.size());
  VOXMOCAP_CHECK(static_cast<int>(depths.size()) == num_sensors,
                 "segment: got " << depths.size() << " depth images for " << num_sensors << " sensors");
  VOXMOCAP_CHECK(static_cast<int>(backgrounds.size()) == num_sensors,
                 "segment: got " << backgrounds.size() << " backgrounds for " << num_sensors << " sensors");
  for (int s = 0; s < num_sensors; ++s) {
    VOXMOCAP_CHECK(depths[s].data && backgrounds[s].data, "segment: sensor '" << rig.sensors[s].name
                                                                              << "' has no depth or background");
    CheckImageSize(rig.sensors[s], depths[s].width, depths[s].height, "segment depth");
    CheckImageSize(rig.sensors[s], backgrounds[s].width, backgrounds[s].height, "segment background");
  }

  std::vector<std::vector<int32_t>> pieces(num_sensors);
  std::vector<std::vector<Component>> components(num_sensors);
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < num_sensors; ++s) {
    std::vector<uint8_t> mask = ForegroundMask(rig.sensors[s], depths[s], backgrounds[s], config);
    components[s] = ForegroundComponents(rig.sensors[s], depths[s], std::move(mask), config, &pieces[s]);
  }

  // Single-linkage clustering of all pieces by horizontal centroid distance.
  struct Piece {
    int sensor;
    const Component* component;
  };
  std::vector<Piece> all;
  for (int s = 0; s < num_sensors; ++s) {
    for (const Component& c : components[s]) all.push_back({s, &c});
  }
  std::vector<int> parent(all.size());
  std::iota(parent.begin(), parent.end(), 0);
  const double r2 = config.match_radius_m * config.match_radius_m;
  for (size_t i = 0; i < all.size(); ++i) {
    for (size_t j = i + 1; j < all.size(); ++j) {
      const Eigen::Vector2d d = (all[i].component->centroid_m - all[j].component->centroid_m).head<2>();
      if (d.squaredNorm() <= r2) parent[Find(parent, i)] = Find(parent, j);
    }
  }
  std::vector<int> cluster_of(all.size());
  std::vector<int> roots;
  for (size_t i = 0; i < all.size(); ++i) {
    const int root = Find(parent, i);
    auto it = std::find(roots.begin(), roots.end(), root);
    cluster_of[i] = static_cast<int>(it - roots.begin());
    if (it == roots.end()) roots.push_back(root);
  }
  std::vector<Person> clusters(roots.size());
  for (auto& p : clusters) p.pixels_per_sensor.assign(num_sensors, 0);
  for (size_t i = 0; i < all.size(); ++i) {
    Person& p = clusters[cluster_of[i]];
    p.pixels_per_sensor[all[i].sensor] += all[i].component->num_pixels;
    p.centroid_m += all[i].component->centroid_m * all[i].component->num_pixels;
  }
  std::vector<int> order(clusters.size());
  std::iota(order.begin(), order.end(), 0);
  auto total = [&](int c) {
    return std::accumulate(clusters[c].pixels_per_sensor.begin(), clusters[c].pixels_per_sensor.end(), 0);
  };
  for (int c = 0; c < static_cast<int>(clusters.size()); ++c) clusters[c].centroid_m /= std::max(1, total(c));
  // Keep the largest max_persons, then number them in a stable spatial order.
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return total(a) > total(b); });
  if (static_cast<int>(order.size()) > config.max_persons) order.resize(config.max_persons);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const auto& ca = clusters[a].centroid_m;
    const auto& cb = clusters[b].centroid_m;
    return ca.x() != cb.x() ? ca.x() < cb.x() : ca.y() < cb.y();
  });
  std::vector<int> person_of_cluster(clusters.size(), 0);
  Segmentation out;
  for (size_t rank = 0; rank < order.size(); ++rank) {
    person_of_cluster[order[rank]] = static_cast<int>(rank) + 1;
    Person p = clusters[order[rank]];
    p.id = static_cast<int>(rank) + 1;
    out.persons.push_back(p);
  }

  // Paint each sensor's label image with the person id of each kept piece.
  std::vector<std::vector<int>> person_of_piece(num_sensors);
  for (int s = 0; s < num_sensors; ++s) person_of_piece[s].assign(components[s].size() + 1, 0);
  for (size_t i = 0; i < all.size(); ++i) {
    person_of_piece[all[i].sensor][all[i].component->id] = person_of_cluster[cluster_of[i]];
  }
  out.labels.resize(num_sensors);
  for (int s = 0; s < num_sensors; ++s) {
    out.widths.push_back(depths[s].width);
    out.heights.push_back(depths[s].height);
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < num_sensors; ++s) {
    out.labels[s].resize(pieces[s].size());
    const int32_t* piece = pieces[s].data();
    const int* person_of = person_of_piece[s].data();
    uint8_t* label = out.labels[s].data();
    for (size_t i = 0; i < pieces[s].size(); ++i) label[i] = static_cast<uint8_t>(person_of[piece[i]]);
    MarkNoSurface(depths[s], backgrounds[s], config.no_surface_margin_px, &out.labels[s]);
  }
  return out;
}

}  // namespace voxmocap
