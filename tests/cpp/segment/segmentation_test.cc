#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <random>

#include "test_scenes.h"
#include "voxmocap/segment/background_model.h"
#include "voxmocap/segment/person_matching.h"

namespace voxmocap {
namespace {

using testing::RenderScene;
using testing::RingRig;
using testing::Room;

std::vector<Solid> RoomWithChair() {
  auto solids = Room();
  solids.push_back(Solid::Box({1.0, 1.1, 0.45}, {0.25, 0.25, 0.45}, Eigen::Matrix3d::Identity(), 110));
  return solids;
}

std::vector<Solid> Person(double x, double y, uint8_t id) {
  return {Solid::Box({x, y, 0.42}, {0.08, 0.16, 0.42}, Eigen::Matrix3d::Identity(), id),
          Solid::Cylinder({x, y, 0.84}, {x, y, 1.45}, 0.16, id), Solid::Sphere({x, y, 1.58}, 0.11, id)};
}

TEST(BackgroundModel, MedianIgnoresFlickerAndMarksNeverReadPixelsUnknown) {
  BackgroundModel model(4, 1);
  std::mt19937 rng(3);
  for (int f = 0; f < 21; ++f) {
    std::vector<uint16_t> frame = {2000, 3000, 0, 1500};
    frame[0] = static_cast<uint16_t>(2000 + (f % 3) - 1);  // +-1 mm of noise
    if (f % 4 == 0) frame[1] = 0;                        // a flickering reading
    if (f == 5) frame[3] = 600;                          // one outlier
    if (f < 5) frame[2] = 1000;                          // read in too few frames
    model.Add({frame.data(), 4, 1});
  }
  model.Finalize(0.5);
  EXPECT_EQ(model.depth_mm()[0], 2000);
  EXPECT_EQ(model.depth_mm()[1], 3000);
  EXPECT_EQ(model.depth_mm()[2], 0);
  EXPECT_EQ(model.depth_mm()[3], 1500);
}

TEST(BackgroundModel, RejectsMisuse) {
  BackgroundModel model(4, 2);
  EXPECT_THROW(model.Finalize(), std::invalid_argument);
  std::vector<uint16_t> small(4, 0);
  EXPECT_THROW(model.Add({small.data(), 2, 2}), std::invalid_argument);
  EXPECT_THROW(BackgroundModel(0, 5), std::invalid_argument);
}

struct Scored {
  double precision, recall;
};

// How well label `label` in a sensor's image matches the pixels of object `id`.
Scored Score(const std::vector<uint8_t>& labels, const std::vector<uint8_t>& truth_ids, int label, int id) {
  int64_t tp = 0, fp = 0, fn = 0;
  for (size_t i = 0; i < labels.size(); ++i) {
    const bool predicted = labels[i] == label, actual = truth_ids[i] == id;
    tp += predicted && actual;
    fp += predicted && !actual;
    fn += !predicted && actual;
  }
  return {tp / std::max(1.0, double(tp + fp)), tp / std::max(1.0, double(tp + fn))};
}

TEST(Segmentation, SeparatesTwoPeopleAndIgnoresTheChair) {
  const Rig rig = RingRig(3, 2.6, 1.3, {0, 0, 0.9});
  AnalyticScene empty{RoomWithChair()};
  const auto background_frames = RenderScene(rig, empty);
  std::vector<BackgroundModel> models;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    models.emplace_back(640, 480);
    models[s].Add({background_frames.depth[s].data(), 640, 480});
    models[s].Finalize();
  }
  AnalyticScene scene = empty;
  for (const Solid& s : Person(-0.7, 0.2, 1)) scene.solids.push_back(s);
  for (const Solid& s : Person(0.6, -0.3, 2)) scene.solids.push_back(s);
  std::vector<std::vector<uint16_t>> depth;
  std::vector<std::vector<uint8_t>> ids;
  for (const Sensor& s : rig.sensors) {
    depth.emplace_back();
    ids.emplace_back();
    scene.Render(s, 8.0, &depth.back(), &ids.back());
  }
  std::vector<DepthView> d, b;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    d.push_back({depth[s].data(), 640, 480});
    b.push_back(models[s].view());
  }
  const Segmentation seg = SegmentFrameSet(rig, d, b);
  ASSERT_EQ(seg.persons.size(), 2u);
  // Persons are numbered by centroid x: the one at x = -0.7 is person 1.
  EXPECT_NEAR(seg.persons[0].centroid_m.x(), -0.7, 0.05);
  EXPECT_NEAR(seg.persons[1].centroid_m.x(), 0.6, 0.05);
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    for (int p = 1; p <= 2; ++p) {
      const Scored score = Score(seg.labels[s], ids[s], p, p);
      EXPECT_GT(score.precision, 0.99) << "sensor " << s << " person " << p;
      // The feet meet the floor within the margin, so a little of the legs is lost.
      EXPECT_GT(score.recall, 0.93) << "sensor " << s << " person " << p;
    }
    int64_t chair_labelled = 0;
    for (size_t i = 0; i < ids[s].size(); ++i) chair_labelled += ids[s][i] == 110 && seg.labels[s][i] != 0;
    EXPECT_EQ(chair_labelled, 0) << "sensor " << s;
  }
}

TEST(Segmentation, ADepthJumpSplitsPiecesButMatchingJoinsThemIntoOnePerson) {
  // One sensor sees an arm-like box well in front of the torso: two pieces, one person.
  const Rig rig = RingRig(1, 2.5, 1.2, {0, 0, 1.0}, -M_PI / 2);
  AnalyticScene empty{Room()};
  const auto bg = RenderScene(rig, empty);
  AnalyticScene scene = empty;
  scene.solids.push_back(Solid::Cylinder({0, 0, 0.6}, {0, 0, 1.5}, 0.16, 1));
  scene.solids.push_back(Solid::Box({0.0, -0.45, 1.1}, {0.25, 0.05, 0.04}, Eigen::Matrix3d::Identity(), 1));
  const auto frame = RenderScene(rig, scene);
  const Segmentation seg =
      SegmentFrameSet(rig, {{frame.depth[0].data(), 640, 480}}, {{bg.depth[0].data(), 640, 480}});
  ASSERT_EQ(seg.persons.size(), 1u);
  const Scored score = Score(seg.labels[0], frame.labels[0], 1, 1);
  EXPECT_GT(score.recall, 0.97);
  EXPECT_GT(score.precision, 0.99);
}

TEST(Segmentation, UnknownBackgroundPixelsAndTheWorkingVolume) {
  const Rig rig = RingRig(1, 2.5, 1.2, {0, 0, 1.0}, -M_PI / 2);
  std::vector<uint16_t> bg(640 * 480, 0);      // the background never read
  std::vector<uint16_t> depth(640 * 480, 0);
  for (int row = 100; row < 300; ++row)
    for (int col = 200; col < 300; ++col) depth[row * 640 + col] = 2500;  // inside the volume
  for (int row = 100; row < 300; ++row)
    for (int col = 400; col < 500; ++col) depth[row * 640 + col] = 6000;  // beyond it
  SegmentConfig config;
  const auto mask = ForegroundMask(rig.sensors[0], {depth.data(), 640, 480}, {bg.data(), 640, 480}, config);
  EXPECT_EQ(mask[200 * 640 + 250], 1);
  EXPECT_EQ(mask[200 * 640 + 450], 0);
  EXPECT_EQ(mask[50 * 640 + 50], 0);
}

TEST(Segmentation, TheFourPixelMaskIsTheOnePixelMask) {
  // Readings around the background's margin and across the working volume's faces, on a
  // rendered room and on noise; a width that leaves a tail of 3 pixels after the fours.
  Rig rig = RingRig(3);
  std::mt19937 rng(11);
  SegmentConfig config;
  config.volume_max_m.z() = 1.2;  // a face through the people's height
  const auto frames = RenderScene(rig, AnalyticScene{RoomWithChair()});
  const auto people = RenderScene(rig, [] {
    auto solids = RoomWithChair();
    for (const Solid& p : Person(0.2, -0.1, 1)) solids.push_back(p);
    return AnalyticScene{solids};
  }());
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    const std::vector<uint16_t>& bg = frames.depth[s];
    std::vector<uint16_t> depth = people.depth[s];
    std::uniform_int_distribution<int> jitter(-80, 80), pick(0, 9);
    for (size_t i = 0; i < depth.size(); ++i) {
      const int k = pick(rng);
      if (k == 0) depth[i] = 0;
      if (k == 1 && bg[i] != 0) depth[i] = static_cast<uint16_t>(std::max(1, bg[i] + jitter(rng)));
    }
    const Sensor& sensor = rig.sensors[s];
    const DepthView d{depth.data(), 640, 480}, b{bg.data(), 640, 480};
    const auto fast = ForegroundMask(sensor, d, b, config);
    EXPECT_EQ(fast, segment_detail::ForegroundMaskOnePixelAtATime(sensor, d, b, config)) << s;
    EXPECT_GT(std::count(fast.begin(), fast.end(), 1), 1000) << s;
    // 637 columns of the same pixels.
    Sensor narrow = sensor;
    narrow.intrinsics.width = 637;
    std::vector<uint16_t> depth_n, bg_n;
    for (int row = 0; row < 480; ++row) {
      depth_n.insert(depth_n.end(), depth.begin() + row * 640, depth.begin() + row * 640 + 637);
      bg_n.insert(bg_n.end(), bg.begin() + row * 640, bg.begin() + row * 640 + 637);
    }
    const DepthView dn{depth_n.data(), 637, 480}, bn{bg_n.data(), 637, 480};
    EXPECT_EQ(ForegroundMask(narrow, dn, bn, config),
              segment_detail::ForegroundMaskOnePixelAtATime(narrow, dn, bn, config)) << s;
  }
}

TEST(Segmentation, EmptySceneHasNobody) {
  const Rig rig = RingRig(3);
  AnalyticScene empty{RoomWithChair()};
  const auto frames = RenderScene(rig, empty);
  std::vector<DepthView> d;
  for (auto& f : frames.depth) d.push_back({f.data(), 640, 480});
  const Segmentation seg = SegmentFrameSet(rig, d, d);
  EXPECT_TRUE(seg.persons.empty());
  for (size_t s = 0; s < seg.labels.size(); ++s) {
    const auto& l = seg.labels[s];
    // Background, or free space where the rays leave the rendered range (depth 0 there).
    for (size_t i = 0; i < l.size(); ++i) {
      ASSERT_TRUE(l[i] == 0 || (l[i] == kNoSurfaceLabel && frames.depth[s][i] == 0)) << i;
    }
  }
}

TEST(Segmentation, FarFreeSpaceIsMarkedButHolesNextToAPersonAreNot) {
  // Far wall beyond range: no reading in the background nor now. A person stands in
  // front; one hole on the person's edge must stay unknown, far pixels become free space.
  const Rig rig = RingRig(1, 2.5, 1.2, {0, 0, 1.0}, -M_PI / 2);
  std::vector<uint16_t> bg(640 * 480, 0), depth(640 * 480, 0);
  for (int row = 100; row < 400; ++row)
    for (int col = 280; col < 360; ++col) depth[row * 640 + col] = 2500;
  depth[250 * 640 + 280] = 0;  // a dropout on the person's edge
  const Segmentation seg = SegmentFrameSet(rig, {{depth.data(), 640, 480}}, {{bg.data(), 640, 480}});
  ASSERT_EQ(seg.persons.size(), 1u);
  EXPECT_EQ(seg.labels[0][250 * 640 + 280], 0);
  EXPECT_EQ(seg.labels[0][250 * 640 + 275], 0);  // within the margin
  EXPECT_EQ(seg.labels[0][250 * 640 + 100], kNoSurfaceLabel);
  EXPECT_EQ(seg.labels[0][250 * 640 + 300], 1);
}

// Free space is marked farther than the margin from every person pixel, all round the
// person (the margin's ellipse, measured here against an image-wide dilation), also where
// the person touches the image's edge.
TEST(Segmentation, FreeSpaceKeepsTheMarginAllRoundThePerson) {
  const Rig rig = RingRig(1, 2.5, 1.2, {0, 0, 1.0}, -M_PI / 2);
  std::vector<uint16_t> bg(640 * 480, 0), depth(640 * 480, 0);
  for (int row = 0; row < 300; ++row)
    for (int col = 300 + row / 10; col < 380; ++col) depth[row * 640 + col] = 2500;
  const Segmentation seg = SegmentFrameSet(rig, {{depth.data(), 640, 480}}, {{bg.data(), 640, 480}});
  ASSERT_EQ(seg.persons.size(), 1u);
  const int margin = SegmentConfig{}.no_surface_margin_px;
  cv::Mat person(480, 640, CV_8U);
  for (int i = 0; i < 640 * 480; ++i) person.data[i] = seg.labels[0][i] == 1 ? 255 : 0;
  cv::dilate(person, person, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * margin + 1, 2 * margin + 1}));
  int near = 0;
  for (int i = 0; i < 640 * 480; ++i) {
    if (seg.labels[0][i] == 1) continue;
    ASSERT_EQ(seg.labels[0][i], person.data[i] ? 0 : kNoSurfaceLabel) << "pixel " << i % 640 << ", " << i / 640;
    near += person.data[i] != 0;
  }
  EXPECT_GT(near, 1000);  // the margin's band is there
}

// The plain definitions segmentation is held to: each piece grown from the first
// foreground pixel in image order not yet in a kept piece (a dropped piece's pixels free
// again, and a start again), one label image of piece ids; free space by an image-wide
// dilation of the person pixels.
std::vector<Component> PlainPieces(const Sensor& sensor, const DepthView& depth, std::vector<uint8_t> mask,
                                   const SegmentConfig& c, std::vector<int32_t>* labels) {
  const int w = depth.width, h = depth.height;
  cv::Mat m(h, w, CV_8U, mask.data());
  const int size = 2 * c.open_radius_px + 1;
  cv::morphologyEx(m, m, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {size, size}));
  labels->assign(static_cast<size_t>(w) * h, 0);
  std::vector<Component> kept;
  for (int start = 0; start < w * h; ++start) {
    if (!mask[start] || (*labels)[start] != 0) continue;
    std::vector<int> members, stack{start};
    (*labels)[start] = -1;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      members.push_back(i);
      const double z = depth.data[i] * 1e-3;
      const int jump_mm = static_cast<int>(1000.0 * (c.depth_jump_m + c.depth_jump_per_m2 * z * z));
      const int col = i % w, row = i / w;
      for (const auto& n : {std::pair{col - 1, row}, {col + 1, row}, {col, row - 1}, {col, row + 1}}) {
        if (n.first < 0 || n.first >= w || n.second < 0 || n.second >= h) continue;
        const int j = n.second * w + n.first;
        if (!mask[j] || (*labels)[j] != 0 || std::abs(depth.data[j] - depth.data[i]) > jump_mm) continue;
        (*labels)[j] = -1;
        stack.push_back(j);
      }
    }
    const bool keep = static_cast<int>(members.size()) >= c.min_component_px;
    Component comp;
    comp.id = static_cast<int>(kept.size()) + 1;
    comp.num_pixels = static_cast<int>(members.size());
    for (const int i : members) {
      (*labels)[i] = keep ? comp.id : 0;
      comp.centroid_m += BackProjectPixel(sensor, i % w, i / w, depth.data[i]);
    }
    comp.centroid_m /= comp.num_pixels;
    if (keep) kept.push_back(comp);
  }
  return kept;
}

// Depth and background with what makes segmentation's shortcuts matter: many small pieces
// (specks of noise in front of the room, dropped, some of them touching the person), holes
// on the person, and a patch behind and around the person that never read (`patch_px`
// square, 0 for none; the whole image for a room beyond range).
void NoisyScene(const Rig& rig, int sensor, int patch_px, std::vector<uint16_t>* depth, std::vector<uint16_t>* bg) {
  const auto room = RenderScene(rig, AnalyticScene{RoomWithChair()});
  const auto people = RenderScene(rig, [] {
    auto solids = RoomWithChair();
    for (const Solid& p : Person(0.2, -0.1, 1)) solids.push_back(p);
    for (const Solid& p : Person(-0.9, 0.6, 2)) solids.push_back(p);
    return AnalyticScene{solids};
  }());
  *bg = room.depth[sensor];
  *depth = people.depth[sensor];
  std::mt19937 rng(5 + sensor);
  std::uniform_int_distribution<int> pick(0, 199), speck(150, 400);
  for (size_t i = 0; i < depth->size(); ++i) {
    const int k = pick(rng);
    if (k < 6) (*depth)[i] = 0;
    if (k == 6 && (*bg)[i] > 1000) {
      // A speck of 2 x 2 pixels well in front of the room.
      for (size_t j : {i, i + 1, i + 640, i + 641}) {
        if (j < depth->size()) (*depth)[j] = static_cast<uint16_t>((*bg)[i] - speck(rng) * 2);
      }
    }
  }
  if (patch_px <= 0) return;
  int col_sum = 0, row_sum = 0, n = 0;
  for (int i = 0; i < 640 * 480; ++i) {
    if (people.labels[sensor][i] == 1) col_sum += i % 640, row_sum += i / 640, ++n;
  }
  if (n == 0) return;
  for (int row = std::max(0, row_sum / n - patch_px / 2); row < std::min(480, row_sum / n + patch_px / 2); ++row) {
    for (int col = std::max(0, col_sum / n - patch_px / 2); col < std::min(640, col_sum / n + patch_px / 2); ++col) {
      (*bg)[row * 640 + col] = 0;
      if (people.labels[sensor][row * 640 + col] == 0) (*depth)[row * 640 + col] = 0;  // not a person
    }
  }
}

TEST(Segmentation, PiecesAndLabelsAreThoseOfThePlainDefinitions) {
  const Rig rig = RingRig(3);
  const SegmentConfig config;
  for (const int patch_px : {0, 60, 4000}) {
    std::vector<std::vector<uint16_t>> depth(3), bg(3);
    std::vector<DepthView> d, b;
    for (int s = 0; s < 3; ++s) {
      NoisyScene(rig, s, patch_px, &depth[s], &bg[s]);
      d.push_back({depth[s].data(), 640, 480});
      b.push_back({bg[s].data(), 640, 480});
    }
    const Segmentation seg = SegmentFrameSet(rig, d, b, config);
    ASSERT_EQ(seg.persons.size(), 2u) << patch_px;
    int64_t blank_near = 0, blank_far = 0;
    for (int s = 0; s < 3; ++s) {
      const Sensor& sensor = rig.sensors[s];
      const std::vector<uint8_t> mask = ForegroundMask(sensor, d[s], b[s], config);
      std::vector<int32_t> plain_ids, ids;
      const std::vector<Component> plain = PlainPieces(sensor, d[s], mask, config, &plain_ids);
      const std::vector<Component> pieces = ForegroundComponents(sensor, d[s], mask, config, &ids);
      ASSERT_EQ(pieces.size(), plain.size()) << patch_px << " " << s;
      EXPECT_GT(pieces.size(), 2u);
      for (size_t k = 0; k < pieces.size(); ++k) {
        EXPECT_EQ(pieces[k].num_pixels, plain[k].num_pixels);
        EXPECT_EQ(pieces[k].centroid_m, plain[k].centroid_m);  // the same sums in the same order
      }
      ASSERT_EQ(ids, plain_ids) << patch_px << " " << s;
      // Each piece carries one person label (or none); painted, then free space marked.
      std::vector<int> person_of(plain.size() + 1, -1);
      person_of[0] = 0;
      for (int i = 0; i < 640 * 480; ++i) {
        if (plain_ids[i] == 0) continue;
        const int label = seg.labels[s][i];
        ASSERT_TRUE(person_of[plain_ids[i]] == -1 || person_of[plain_ids[i]] == label) << i;
        person_of[plain_ids[i]] = label;
      }
      cv::Mat near(480, 640, CV_8U);
      for (int i = 0; i < 640 * 480; ++i) near.data[i] = person_of[plain_ids[i]] > 0 ? 255 : 0;
      const int m = config.no_surface_margin_px;
      cv::dilate(near, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * m + 1, 2 * m + 1}));
      for (int i = 0; i < 640 * 480; ++i) {
        const int painted = person_of[plain_ids[i]];
        const bool blank = (depth[s][i] | bg[s][i]) == 0 && painted == 0;
        ASSERT_EQ(seg.labels[s][i], blank && !near.data[i] ? kNoSurfaceLabel : painted)
            << patch_px << " sensor " << s << " pixel " << i % 640 << ", " << i / 640;
        blank_near += blank && near.data[i];
        blank_far += blank && !near.data[i];
      }
    }
    // Both ways of asking about the margin are reached: a few blank pixels near the people
    // (asked one at a time; patches 0 and 60) and a box full of them (dilated; 4000).
    EXPECT_GT(blank_near, 20) << patch_px;
    if (patch_px > 1000) EXPECT_GT(blank_far, 10000) << patch_px;
  }
}

TEST(Segmentation, RejectsMismatchedInput) {
  const Rig rig = RingRig(2);
  std::vector<uint16_t> img(640 * 480, 1000);
  const DepthView v{img.data(), 640, 480};
  EXPECT_THROW(SegmentFrameSet(rig, {v}, {v, v}), std::invalid_argument);
  EXPECT_THROW(SegmentFrameSet(rig, {v, {img.data(), 320, 480}}, {v, v}), std::invalid_argument);
  SegmentConfig bad;
  bad.match_radius_m = 0;
  EXPECT_THROW(SegmentFrameSet(rig, {v, v}, {v, v}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap
