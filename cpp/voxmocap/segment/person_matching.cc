#include "voxmocap/segment/person_matching.h"

#include <algorithm>
#include <climits>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "voxmocap/core/check.h"

namespace voxmocap {

namespace {

// The bounding box of the pixels painted with a person (cols [col_lo, col_hi], rows
// [row_lo, row_hi]); empty when col_hi < col_lo.
struct PaintedBox {
  int col_lo = INT_MAX, col_hi = -1, row_lo = INT_MAX, row_hi = -1;
  void Add(const Component& c) {
    col_lo = std::min(col_lo, c.col_lo), col_hi = std::max(col_hi, c.col_hi);
    row_lo = std::min(row_lo, c.row_lo), row_hi = std::max(row_hi, c.row_hi);
  }
};

// Whether a person pixel lies under the structuring element centred on (col, row): the
// dilation of the person mask, asked at one pixel.
bool NearPerson(const uint8_t* label, int w, int h, int col, int row, const std::vector<cv::Point>& offsets) {
  for (const cv::Point& o : offsets) {
    const int c = col + o.x, r = row + o.y;
    if (c >= 0 && c < w && r >= 0 && r < h && label[static_cast<size_t>(r) * w + c] != 0) return true;
  }
  return false;
}

// Labels kNoSurfaceLabel the pixels that read nothing now and never read in the empty
// scene, farther than margin_px from any person pixel (outside the ellipse of that radius
// around each). Outside the people's box grown by the margin no person pixel is that near.
// Inside it, the few pixels that read nothing are asked one at a time; the whole box is
// dilated (a wide ellipse, the costliest step of segmentation) only when they are many.
void MarkNoSurface(const DepthView& depth, const DepthView& background, int margin_px, const PaintedBox& painted,
                   std::vector<uint8_t>* labels) {
  const int w = depth.width, h = depth.height;
  uint8_t* label = labels->data();
  const uint16_t* d = depth.data;
  const uint16_t* b = background.data;
  cv::Rect box;
  std::vector<int32_t> far_in_box;  // the box's pixels that read nothing, away from people
  if (painted.col_hi >= 0) {
    const int grow = std::max(0, margin_px);
    box = cv::Rect(cv::Point(std::max(0, painted.col_lo - grow), std::max(0, painted.row_lo - grow)),
                   cv::Point(std::min(w, painted.col_hi + grow + 1), std::min(h, painted.row_hi + grow + 1)));
    std::vector<int32_t> blank;
    for (int row = box.y; row < box.y + box.height; ++row) {
      for (int col = box.x; col < box.x + box.width; ++col) {
        const size_t i = static_cast<size_t>(row) * w + col;
        if ((d[i] | b[i]) == 0 && label[i] == 0) blank.push_back(static_cast<int32_t>(i));
      }
    }
    const int size = 2 * margin_px + 1;
    const cv::Mat element =
        margin_px > 0 ? cv::getStructuringElement(cv::MORPH_ELLIPSE, {size, size}) : cv::Mat::ones(1, 1, CV_8U);
    std::vector<cv::Point> offsets;
    for (int r = 0; r < element.rows; ++r) {
      for (int c = 0; c < element.cols; ++c) {
        if (element.at<uint8_t>(r, c)) offsets.emplace_back(c - element.cols / 2, r - element.rows / 2);
      }
    }
    // Asking one pixel costs up to |offsets| reads; dilating costs about that per pixel of
    // the box divided by the row filters' sharing (~8).
    if (blank.size() * offsets.size() <= static_cast<size_t>(box.area()) * 8) {
      for (const int32_t i : blank) {
        if (!NearPerson(label, w, h, i % w, i / w, offsets)) far_in_box.push_back(i);
      }
    } else {
      cv::Mat near_person(box.height, box.width, CV_8U);
      for (int r = 0; r < box.height; ++r) {
        const uint8_t* l = label + static_cast<size_t>(box.y + r) * w + box.x;
        uint8_t* p = near_person.ptr<uint8_t>(r);
        for (int col = 0; col < box.width; ++col) p[col] = l[col] != 0 ? 255 : 0;
      }
      if (margin_px > 0) cv::dilate(near_person, near_person, element);
      for (const int32_t i : blank) {
        if (!near_person.at<uint8_t>(i / w - box.y, i % w - box.x)) far_in_box.push_back(i);
      }
    }
  }
  // Raw pointers and selects instead of branches: the loops run over every pixel and
  // vectorise so (a store through the vector would make the compiler reload its data).
  for (int row = 0; row < h; ++row) {
    const size_t base = static_cast<size_t>(row) * w;
    uint8_t* l = label + base;
    const uint16_t* dr = d + base;
    const uint16_t* br = b + base;
    const bool in_box_rows = box.height > 0 && row >= box.y && row < box.y + box.height;
    const int skip_lo = in_box_rows ? box.x : w, skip_hi = in_box_rows ? box.x + box.width : w;
    for (int col = 0; col < skip_lo; ++col) l[col] = (dr[col] | br[col]) == 0 ? kNoSurfaceLabel : l[col];
    for (int col = skip_hi; col < w; ++col) l[col] = (dr[col] | br[col]) == 0 ? kNoSurfaceLabel : l[col];
  }
  for (const int32_t i : far_in_box) label[i] = kNoSurfaceLabel;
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

  // Each sensor's pieces with their pixels listed: the label images are painted from the
  // lists, so no pass over a whole image holds piece ids.
  std::vector<std::vector<std::vector<int32_t>>> pieces(num_sensors);
  std::vector<std::vector<Component>> components(num_sensors);
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < num_sensors; ++s) {
    std::vector<uint8_t> mask = ForegroundMask(rig.sensors[s], depths[s], backgrounds[s], config);
    components[s] = ForegroundPieces(rig.sensors[s], depths[s], std::move(mask), config, &pieces[s]);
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
    const int w = depths[s].width;
    out.labels[s].assign(static_cast<size_t>(w) * depths[s].height, 0);
    uint8_t* label = out.labels[s].data();
    PaintedBox painted;
    for (const Component& c : components[s]) {
      const uint8_t person = static_cast<uint8_t>(person_of_piece[s][c.id]);
      if (person == 0) continue;  // a piece of no kept person stays background
      for (const int32_t i : pieces[s][c.id - 1]) label[i] = person;
      painted.Add(c);
    }
    MarkNoSurface(depths[s], backgrounds[s], config.no_surface_margin_px, painted, &out.labels[s]);
  }
  return out;
}

}  // namespace voxmocap
