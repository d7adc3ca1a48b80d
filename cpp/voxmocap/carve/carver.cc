#include "voxmocap/carve/carver.h"

#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "voxmocap/carve/hidden_volume.h"
#include "voxmocap/core/check.h"
#include "voxmocap/core/threads.h"

namespace voxmocap {

void CarveConfig::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(free_space_tolerance_m) && free_space_tolerance_m >= 0,
                 "carve.free_space_tolerance_m: must be >= 0, got " << free_space_tolerance_m);
  VOXMOCAP_CHECK(std::isfinite(free_space_tolerance_per_m2) && free_space_tolerance_per_m2 >= 0,
                 "carve.free_space_tolerance_per_m2: must be >= 0, got " << free_space_tolerance_per_m2);
  CheckThreadCount(num_threads, "carve.num_threads");
  VOXMOCAP_CHECK(behind_scene_min_views >= 0 && behind_scene_min_views <= 1000,
                 "carve.behind_scene_min_views: must be in [0, 1000], got " << behind_scene_min_views);
  VOXMOCAP_CHECK(!std::isnan(floor_z_m) && floor_z_m < std::numeric_limits<double>::infinity(),
                 "carve.floor_z_m: must be a height or -inf (no floor), got " << floor_z_m);
  VOXMOCAP_CHECK(std::isfinite(max_behind_surface_m) && max_behind_surface_m >= 0,
                 "carve.max_behind_surface_m: must be >= 0 (0: off), got " << max_behind_surface_m);
}

namespace carve_detail {

void CheckInputs(const Rig& rig, const std::vector<SensorImages>& images, int person,
                 const GridSpec& grid, const CarveConfig& config) {
  rig.Validate();
  grid.Validate();
  config.Validate();
  VOXMOCAP_CHECK(images.size() == rig.sensors.size(),
                 "carve: got images for " << images.size() << " sensors, the rig has " << rig.sensors.size());
  VOXMOCAP_CHECK(person >= 1 && person <= kMaxPersonLabel,
                 "carve: person must be a label in 1.." << kMaxPersonLabel << ", got " << person);
  for (size_t s = 0; s < images.size(); ++s) {
    const std::string what = "carve: sensor '" + rig.sensors[s].name + "'";
    VOXMOCAP_CHECK(images[s].depth.data && images[s].labels.data, what << ": missing depth or labels");
    CheckImageSize(rig.sensors[s], images[s].depth.width, images[s].depth.height, what + " depth");
    CheckImageSize(rig.sensors[s], images[s].labels.width, images[s].labels.height, what + " labels");
  }
}

}  // namespace carve_detail

namespace {

using carve_detail::PixelVote;
using carve_detail::PixelVoteOf;
using carve_detail::ToCamera;

// Voxels per block edge: 4^3 = 64 voxels decided by one rectangle lookup per sensor.
constexpr int kBlock = 4;

struct SensorContext {
  const Sensor* sensor;
  const SensorImages* images;
  Eigen::Matrix<double, 3, 4> camera_from_world;
  bool distorted;
  // Integral image ((w + 1) x (h + 1)) of pixels that carve every voxel of the grid projecting
  // on them: background read beyond the grid's far end (or any background, if scenery in
  // front carves), and what the policies make carving. Only its part over `window` is built:
  // element (col, row) there counts the certain pixels of [window.col0, col) x [window.row0, row),
  // which gives the same rectangle sums as the whole image's for rectangles inside the window.
  std::vector<int32_t> certain_sum;
  // Where the grid can project: array columns col0..col1 and rows row0..row1 (inclusive),
  // pixel rows row0..row1 - 1 built. Carve sets it around the grid corners' projections.
  struct Window {
    int col0 = 0, col1 = 0, row0 = 0, row1 = 0;
  } window;
  // What StartCertainSum settles for BuildCertainRow.
  int person = 0;
  bool no_reading_carves = false, occluded_carves = false, scene_carves = false;
  uint32_t free_beyond_mm = 65536;

  bool ProjectVoxel(const Eigen::Vector3d& p, int* col, int* row) const {
    if (!(p.z() > 0)) return false;
    const Intrinsics& k = sensor->intrinsics;
    const Eigen::Vector2d uv = distorted ? k.Project(p) : carve_detail::PinholeUv(k, p);
    return PixelOf(k, uv.x(), uv.y(), col, row);
  }

  // Prepares the integral image for BuildCertainRow and SumCertainColumns. far_z_m: the
  // largest camera depth of the grid's corners; a background reading beyond it (plus the
  // tolerance) puts every voxel of the grid in free space.
  void StartCertainSum(int person_label, const CarveConfig& c, double far_z_m, const Window& where) {
    const int w = sensor->intrinsics.width, h = sensor->intrinsics.height;
    window = where;
    certain_sum.resize(static_cast<size_t>(w + 1) * (h + 1));
    // The row above the window's first.
    std::fill_n(certain_sum.begin() + static_cast<size_t>(window.row0) * (w + 1) + window.col0,
                window.col1 - window.col0 + 1, 0);
    person = person_label;
    no_reading_carves = c.no_reading == CarvePolicy::kCarve;
    occluded_carves = c.occluded == CarvePolicy::kCarve;
    scene_carves = c.behind_scene == CarvePolicy::kCarve;
    // Millimetres beyond which a background reading frees the whole grid: the smallest d with
    // far_z_m < d - tolerance(d), found by stepping (the tolerance grows with d).
    free_beyond_mm = 65536;
    for (uint32_t mm = static_cast<uint32_t>(std::max(0.0, far_z_m * 1e3)); mm < 65536; ++mm) {
      const double depth_m = mm * 1e-3;
      if (far_z_m < depth_m - carve_detail::FreeSpaceTolerance(c, depth_m)) {
        free_beyond_mm = mm;
        break;
      }
    }
  }

  // Pixel row `row` of the integral image before the columns are summed: the running count of
  // certain pixels along the window's part of the row. Rows are independent (the cores share them).
  void BuildCertainRow(int row) {
    const int w = sensor->intrinsics.width;
    const uint16_t* d = images->depth.data + static_cast<size_t>(row) * w;
    const uint8_t* l = images->labels.data + static_cast<size_t>(row) * w;
    int32_t* out = &certain_sum[static_cast<size_t>(row + 1) * (w + 1)];
    out[window.col0] = 0;
    int32_t run = 0;
    for (int col = window.col0; col < window.col1; ++col) {
      // Branchless: which case holds changes from pixel to pixel along a silhouette.
      const bool certain_without_reading = no_reading_carves | (l[col] == kNoSurfaceLabel);
      const bool certain_scenery = scene_carves | (d[col] >= free_beyond_mm);
      const bool certain_other = (l[col] != person) & occluded_carves;
      const bool certain = d[col] == 0 ? certain_without_reading : (l[col] == 0 ? certain_scenery : certain_other);
      run += certain;
      out[col + 1] = run;
    }
  }

  // Completes the integral image: each row adds the one above it, a row at a time (the
  // compiler vectorises the row).
  void SumCertainColumns() {
    const int w = sensor->intrinsics.width;
    for (int row = window.row0 + 1; row <= window.row1; ++row) {
      int32_t* out = &certain_sum[static_cast<size_t>(row) * (w + 1)];
      const int32_t* above = out - (w + 1);
      for (int col = window.col0; col <= window.col1; ++col) out[col] += above[col];
    }
  }

  // The projections (u, v) of the corners of the grid's blocks: lattice point (a, b, c) is
  // voxel corner (min(kBlock a, nx), min(kBlock b, ny), min(kBlock c, nz)), u NaN where the
  // point is not in front of the camera. Neighbouring blocks share corners, so each is
  // projected once instead of once for each of the up to 8 blocks and 8 super blocks it bounds.
  std::vector<Eigen::Vector2d> corners;
  Eigen::Vector3i lattice = Eigen::Vector3i::Zero();  // lattice points a side

  // The lattice's slab a, from grid corner expressions that CarvesBlock's tests read.
  void ProjectCornersOfSlab(const GridSpec& grid, int a) {
    const Intrinsics& k = sensor->intrinsics;
    const Eigen::Vector3i& n = grid.size_vox;
    for (int b = 0; b < lattice.y(); ++b) {
      for (int c = 0; c < lattice.z(); ++c) {
        const Eigen::Vector3i i(std::min(kBlock * a, n.x()), std::min(kBlock * b, n.y()), std::min(kBlock * c, n.z()));
        const Eigen::Vector3d corner = grid.origin_m + i.cast<double>() * grid.voxel_size_m;
        const Eigen::Vector3d p = ToCamera(camera_from_world, corner);
        Eigen::Vector2d& uv = corners[(static_cast<size_t>(a) * lattice.y() + b) * lattice.z() + c];
        if (!(p.z() > 1e-3)) {
          uv = {std::numeric_limits<double>::quiet_NaN(), 0.0};
        } else {
          uv = carve_detail::PinholeUv(k, p);
        }
      }
    }
  }

  // Whether this sensor carves every voxel of the block [lo, hi) by itself; lo and hi are
  // voxel corners on the lattice (multiples of kBlock, or the grid's size).
  bool CarvesBlock(const GridSpec& grid, const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
    if (distorted) return false;  // the convex-hull bound below holds for pinhole projection only
    const Intrinsics& k = sensor->intrinsics;
    const Eigen::Vector3i& n = grid.size_vox;
    auto point = [&](int x, int size, int side) { return x == size ? side - 1 : x / kBlock; };
    const int a[2] = {point(lo.x(), n.x(), lattice.x()), point(hi.x(), n.x(), lattice.x())};
    const int b[2] = {point(lo.y(), n.y(), lattice.y()), point(hi.y(), n.y(), lattice.y())};
    const int c[2] = {point(lo.z(), n.z(), lattice.z()), point(hi.z(), n.z(), lattice.z())};
    double u_min = 1e300, u_max = -1e300, v_min = 1e300, v_max = -1e300;
    for (int corner = 0; corner < 8; ++corner) {
      const size_t at_corner =
          (static_cast<size_t>(a[corner & 1]) * lattice.y() + b[(corner >> 1) & 1]) * lattice.z() + c[corner >> 2];
      const Eigen::Vector2d& uv = corners[at_corner];
      if (std::isnan(uv.x())) return false;
      const double u = uv.x(), v = uv.y();
      u_min = std::min(u_min, u);
      u_max = std::max(u_max, u);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
    // The block's voxel centres lie inside the box spanned by its corners, so they project
    // inside the convex hull of the corners' projections; one pixel of margin absorbs
    // rounding.
    if (!(u_min >= 0.5 && v_min >= 0.5 && u_max < k.width - 1.5 && v_max < k.height - 1.5)) return false;
    const int c0 = static_cast<int>(u_min + 0.5) - 1, c1 = static_cast<int>(u_max + 0.5) + 1;
    const int r0 = static_cast<int>(v_min + 0.5) - 1, r1 = static_cast<int>(v_max + 0.5) + 1;
    // Outside the window nothing was counted (never for a block of the grid, whose corners'
    // projections lie inside the grid's; the check makes rounding harmless).
    if (c0 < window.col0 || c1 + 1 > window.col1 || r0 < window.row0 || r1 + 1 > window.row1) return false;
    const int w1 = k.width + 1;
    auto at = [&](int col, int row) { return certain_sum[static_cast<size_t>(row) * w1 + col]; };
    const int64_t sum = at(c1 + 1, r1 + 1) - at(c0, r1 + 1) - at(c1 + 1, r0) + at(c0, r0);
    return sum == static_cast<int64_t>(c1 - c0 + 1) * (r1 - r0 + 1);
  }
};

// One sensor as the four-lane voxel test reads it.
struct LaneSensor {
  const uint16_t* depth;
  const uint8_t* labels;
  int width, height;
  double fx, fy, cx, cy;
  double step_z[3];
};

// What the four-lane test needs of the policies.
struct LanePolicies {
  int person;
  bool outside_carves, no_reading_carves, occluded_carves, scene_carves;
  double tolerance_m, tolerance_per_m2;
  int min_views;
};

// The voxel test of the voxels iz0 .. iz0 + 3 of one grid column, four at once, for those
// whose bit is set in `lanes`: writes out[iz] for each. The same double expressions as
// ProjectVoxel, PixelOf and PixelVoteOf, in the same order (the build contracts nothing into
// fused multiply-adds), so each voxel comes out as the scalar test gives it; the sensors are
// asked lead first until every lane is carved, and the tally of the others does not depend
// on the order. Pinhole sensors only.
__attribute__((target("avx"))) void TestFourVoxels(const LaneSensor* sensors, int num_sensors,
                                                  const Eigen::Vector3d* column, const LanePolicies& c, int iz0,
                                                  unsigned lanes, int* lead, uint8_t* out) {
  const __m256d iz = _mm256_add_pd(_mm256_set1_pd(iz0), _mm256_set_pd(3, 2, 1, 0));
  unsigned carved = 0, hidden = 0;
  // Per lane, the sensors that see the voxel on the person, counted in a vector: lane k of
  // kLaneOnes[bits] is bit k of bits.
  alignas(16) static constexpr int32_t kLaneOnes[16][4] = {
      {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {1, 1, 0, 0}, {0, 0, 1, 0}, {1, 0, 1, 0}, {0, 1, 1, 0}, {1, 1, 1, 0},
      {0, 0, 0, 1}, {1, 0, 0, 1}, {0, 1, 0, 1}, {1, 1, 0, 1}, {0, 0, 1, 1}, {1, 0, 1, 1}, {0, 1, 1, 1}, {1, 1, 1, 1}};
  __m128i seen = _mm_setzero_si128();
  const int first = *lead;
  for (int k = 0; k < num_sensors; ++k) {
    const unsigned active = lanes & ~carved;
    if (active == 0) break;
    const int s = k == 0 ? first : (k - 1 < first ? k - 1 : k);
    const LaneSensor& q = sensors[s];
    const __m256d px = _mm256_add_pd(_mm256_set1_pd(column[s].x()), _mm256_mul_pd(iz, _mm256_set1_pd(q.step_z[0])));
    const __m256d py = _mm256_add_pd(_mm256_set1_pd(column[s].y()), _mm256_mul_pd(iz, _mm256_set1_pd(q.step_z[1])));
    const __m256d pz = _mm256_add_pd(_mm256_set1_pd(column[s].z()), _mm256_mul_pd(iz, _mm256_set1_pd(q.step_z[2])));
    const __m256d u = _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(q.fx), _mm256_div_pd(px, pz)), _mm256_set1_pd(q.cx));
    const __m256d v = _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(q.fy), _mm256_div_pd(py, pz)), _mm256_set1_pd(q.cy));
    const __m256d half = _mm256_set1_pd(0.5), minus_half = _mm256_set1_pd(-0.5);
    __m256d ok = _mm256_cmp_pd(pz, _mm256_setzero_pd(), _CMP_GT_OQ);
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(u, minus_half, _CMP_GE_OQ));
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(u, _mm256_set1_pd(q.width - 0.5), _CMP_LT_OQ));
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(v, minus_half, _CMP_GE_OQ));
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(v, _mm256_set1_pd(q.height - 0.5), _CMP_LT_OQ));
    const unsigned inside = static_cast<unsigned>(_mm256_movemask_pd(ok)) & active;
    // Lanes outside the image read pixel 0 and are decided by the policy below.
    const __m128i col = _mm256_cvttpd_epi32(_mm256_blendv_pd(_mm256_setzero_pd(), _mm256_add_pd(u, half), ok));
    const __m128i row = _mm256_cvttpd_epi32(_mm256_blendv_pd(_mm256_setzero_pd(), _mm256_add_pd(v, half), ok));
    // The four pixels' readings and labels, loaded one by one (the images carry no padding
    // for a gather's wider reads), then told apart four at once.
    alignas(16) int32_t pixel[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(pixel),
                    _mm_add_epi32(_mm_mullo_epi32(row, _mm_set1_epi32(q.width)), col));
    const __m128i d = _mm_setr_epi32(q.depth[pixel[0]], q.depth[pixel[1]], q.depth[pixel[2]], q.depth[pixel[3]]);
    const __m128i label =
        _mm_setr_epi32(q.labels[pixel[0]], q.labels[pixel[1]], q.labels[pixel[2]], q.labels[pixel[3]]);
    auto lanes_equal = [](__m128i a, __m128i b) {
      return static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a, b))));
    };
    const __m128i zero = _mm_setzero_si128();
    const unsigned no_reading = lanes_equal(d, zero), background = lanes_equal(label, zero),
                   own = lanes_equal(label, _mm_set1_epi32(c.person)),
                   no_surface = lanes_equal(label, _mm_set1_epi32(kNoSurfaceLabel));
    // in_free_space = z < depth - (tolerance_m + tolerance_per_m2 * depth * depth)
    const __m256d dm = _mm256_mul_pd(_mm256_cvtepi32_pd(d), _mm256_set1_pd(1e-3));
    const __m256d tolerance = _mm256_add_pd(_mm256_set1_pd(c.tolerance_m),
                                            _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(c.tolerance_per_m2), dm), dm));
    const unsigned in_free =
        static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(pz, _mm256_sub_pd(dm, tolerance), _CMP_LT_OQ)));
    const unsigned all = 0xF;
    const unsigned other = ~background & ~own & all;
    const unsigned reading = ~no_reading & all;
    const unsigned carves_read =
        (no_reading & ((c.no_reading_carves ? all : 0) | no_surface)) |
        (reading & (in_free | (background & (c.scene_carves ? all : 0)) | (other & (c.occluded_carves ? all : 0))));
    const unsigned carves = (inside & carves_read) | (active & ~inside & (c.outside_carves ? all : 0));
    hidden |= inside & reading & background & ~in_free & (c.scene_carves ? 0 : all);
    const unsigned seen_now = inside & reading & own & ~in_free;
    seen = _mm_add_epi32(seen, _mm_load_si128(reinterpret_cast<const __m128i*>(kLaneOnes[seen_now])));
    if (carves) *lead = s;
    carved |= carves;
  }
  const unsigned few_views = static_cast<unsigned>(
      _mm_movemask_ps(_mm_castsi128_ps(_mm_cmplt_epi32(seen, _mm_set1_epi32(c.min_views)))));
  const unsigned kept = lanes & ~(carved | (hidden & few_views));
  if (lanes == 0xF) {
    // Byte k = bit k of kept (little-endian).
    const uint32_t bytes = (kept & 1u) | ((kept >> 1) & 1u) << 8 | ((kept >> 2) & 1u) << 16 | ((kept >> 3) & 1u) << 24;
    std::memcpy(out + iz0, &bytes, 4);
    return;
  }
  for (int lane = 0; lane < 4; ++lane) {
    if ((lanes >> lane) & 1) out[iz0 + lane] = (kept >> lane) & 1;
  }
}

bool HasAvx() {
  static const bool has = __builtin_cpu_supports("avx");
  return has;
}

}  // namespace

CarveResult Carve(const Rig& rig, const std::vector<SensorImages>& images, int person,
                  const GridSpec& grid, const CarveConfig& config) {
  carve_detail::CheckInputs(rig, images, person, grid, config);
  const int threads = ResolveThreads(config.num_threads, "carve.num_threads");
  const int num_sensors = static_cast<int>(rig.sensors.size());
  std::vector<SensorContext> sensors(num_sensors);
  for (int s = 0; s < num_sensors; ++s) {
    sensors[s].sensor = &rig.sensors[s];
    sensors[s].images = &images[s];
    sensors[s].camera_from_world = rig.sensors[s].CameraFromWorld().topRows<3>();
    sensors[s].distorted = rig.sensors[s].intrinsics.HasDistortion();
  }
  // Each sensor's farthest grid corner (voxel centres lie within the corners' box), and the
  // window of its image that the grid projects into: the integral image is needed only there
  // (a person's grid covers about a quarter of a VGA image).
  std::vector<double> far_z(num_sensors, 0.0);
  std::vector<SensorContext::Window> windows(num_sensors);
  for (int s = 0; s < num_sensors; ++s) {
    const Intrinsics& k = rig.sensors[s].intrinsics;
    double u_min = 1e300, u_max = -1e300, v_min = 1e300, v_max = -1e300;
    bool in_front = true;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d c = grid.origin_m + Eigen::Vector3d((corner & 1) ? grid.size_vox.x() : 0,
                                                                (corner & 2) ? grid.size_vox.y() : 0,
                                                                (corner & 4) ? grid.size_vox.z() : 0) * grid.voxel_size_m;
      const Eigen::Vector3d p = ToCamera(sensors[s].camera_from_world, c);
      far_z[s] = std::max(far_z[s], p.z());
      in_front = in_front && p.z() > 1e-3;
      const Eigen::Vector2d uv = carve_detail::PinholeUv(k, p);
      u_min = std::min(u_min, uv.x()), u_max = std::max(u_max, uv.x());
      v_min = std::min(v_min, uv.y()), v_max = std::max(v_max, uv.y());
    }
    far_z[s] += grid.voxel_size_m;  // margin for rounding
    SensorContext::Window& win = windows[s];
    if (sensors[s].distorted) continue;  // CarvesBlock never asks: nothing to build
    if (!in_front) {
      win = {0, k.width, 0, k.height};
      continue;
    }
    // CarvesBlock's rectangles reach a pixel and a rounding beyond the projections.
    auto clamped = [](double x, int hi) {
      return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(hi)));
    };
    win = {clamped(std::floor(u_min) - 3, k.width), clamped(std::ceil(u_max) + 3, k.width),
           clamped(std::floor(v_min) - 3, k.height), clamped(std::ceil(v_max) + 3, k.height)};
  }
  // The block corners' projections, slabs of every sensor shared between the cores.
  const Eigen::Vector3i lattice = (grid.size_vox.array() + kBlock - 1) / kBlock + 1;
  std::vector<std::pair<int, int>> slabs;  // (sensor, slab)
  for (int s = 0; s < num_sensors; ++s) {
    if (sensors[s].distorted) continue;
    sensors[s].lattice = lattice;
    sensors[s].corners.resize(static_cast<size_t>(lattice.x()) * lattice.y() * lattice.z());
    for (int a = 0; a < lattice.x(); ++a) slabs.emplace_back(s, a);
  }
  // The integral images of certain pixels, every row of every sensor shared between the
  // cores: a parallel loop over sensors leaves a core idle with 3 sensors on 2 cores.
  std::vector<std::pair<int, int>> rows;  // (sensor, row)
  for (int s = 0; s < num_sensors; ++s) {
    sensors[s].StartCertainSum(person, config, far_z[s], windows[s]);
    for (int row = windows[s].row0; row < windows[s].row1; ++row) rows.emplace_back(s, row);
  }
#pragma omp parallel num_threads(threads)
  {
#pragma omp for schedule(static) nowait
    for (size_t k = 0; k < slabs.size(); ++k) sensors[slabs[k].first].ProjectCornersOfSlab(grid, slabs[k].second);
#pragma omp for schedule(static)
    for (size_t k = 0; k < rows.size(); ++k) sensors[rows[k].first].BuildCertainRow(rows[k].second);
#pragma omp for schedule(static, 1)
    for (int s = 0; s < num_sensors; ++s) sensors[s].SumCertainColumns();
  }

  CarveResult result;
  result.grid = grid;
  result.occupancy.assign(grid.NumVoxels(), 0);
  const Eigen::Vector3i n = grid.size_vox;
  const bool outside_carves = config.outside_image == CarvePolicy::kCarve;
  std::vector<carve_detail::VoxelToCamera> to_camera;
  for (const auto& s : sensors) to_camera.emplace_back(s.camera_from_world, grid);

  auto carved_by_one_sensor = [&](const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
    for (int s = 0; s < num_sensors; ++s) {
      if (sensors[s].CarvesBlock(grid, lo, hi)) return true;
    }
    return false;
  };
  // Voxels below the floor are removed (left 0).
  const int first_z = carve_detail::FirstLayerAboveFloor(config, grid);
  // Voxel by voxel, every sensor in turn until one carves, the others' votes kept for the
  // scenery rule: the reference's logic. The sensor that carved the last voxel is asked
  // first, since neighbouring voxels are mostly carved by the same sensor: one carving vote
  // decides whatever the others say, and the tally of a voxel that none carves does not
  // depend on the order, so the order changes nothing but the work.
  // The four-lane test, when the CPU has it and every sensor is a pinhole.
  bool four_lanes = kBlock == 4 && HasAvx();
  for (const SensorContext& s : sensors) four_lanes = four_lanes && !s.distorted;
  std::vector<LaneSensor> lane_sensors;
  for (int s = 0; s < num_sensors; ++s) {
    const Intrinsics& k = rig.sensors[s].intrinsics;
    const Eigen::Vector3d& step = to_camera[s].step_z;
    lane_sensors.push_back({images[s].depth.data, images[s].labels.data, k.width, k.height, k.fx, k.fy, k.cx, k.cy,
                            {step.x(), step.y(), step.z()}});
  }
  const LanePolicies lane_policies{person, outside_carves, config.no_reading == CarvePolicy::kCarve,
                                   config.occluded == CarvePolicy::kCarve, config.behind_scene == CarvePolicy::kCarve,
                                   config.free_space_tolerance_m, config.free_space_tolerance_per_m2,
                                   config.behind_scene_min_views};
  // column: each sensor's camera-frame centre of the voxel column at hand (the caller's
  // scratch, one a thread: this runs for every block that reaches the voxels).
  auto carve_voxels = [&](const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, std::vector<Eigen::Vector3d>& column) {
    int lead = 0;
    if (four_lanes && hi.z() - lo.z() == kBlock) {
      unsigned lanes = 0;
      for (int lane = 0; lane < kBlock; ++lane) lanes |= static_cast<unsigned>(lo.z() + lane >= first_z) << lane;
      if (lanes == 0) return;
      for (int ix = lo.x(); ix < hi.x(); ++ix) {
        for (int iy = lo.y(); iy < hi.y(); ++iy) {
          for (int s = 0; s < num_sensors; ++s) column[s] = to_camera[s].Column(ix, iy);
          TestFourVoxels(lane_sensors.data(), num_sensors, column.data(), lane_policies, lo.z(), lanes, &lead,
                         &result.occupancy[grid.Linear(ix, iy, 0)]);
        }
      }
      return;
    }
    for (int ix = lo.x(); ix < hi.x(); ++ix) {
      for (int iy = lo.y(); iy < hi.y(); ++iy) {
        for (int s = 0; s < num_sensors; ++s) column[s] = to_camera[s].Column(ix, iy);
        uint8_t* out = &result.occupancy[grid.Linear(ix, iy, 0)];
        for (int iz = std::max(lo.z(), first_z); iz < hi.z(); ++iz) {
          unsigned votes = 0;
          for (int k = 0; k < num_sensors; ++k) {
            // lead, then the others in rig order.
            const int s = k == 0 ? lead : (k - 1 < lead ? k - 1 : k);
            const Eigen::Vector3d p = carve_detail::VoxelToCamera::Along(column[s], to_camera[s].step_z, iz);
            int col, row;
            if (sensors[s].ProjectVoxel(p, &col, &row)) {
              carve_detail::AddVote(&votes, PixelVoteOf(config, images[s], person, p.z(), col, row));
            } else if (outside_carves) {
              carve_detail::AddVote(&votes, PixelVote::kCarves);
            }
            if (votes & static_cast<unsigned>(PixelVote::kCarves)) {
              lead = s;
              break;
            }
          }
          out[iz] = !carve_detail::VoxelCarved(config, votes);
        }
      }
    }
  };

  // Two levels of blocks: a super block (kSuper^3 blocks) that one sensor sees entirely on
  // background is skipped whole, then each block inside the others, then voxels.
  constexpr int kSuper = 4;
  constexpr int kSuperVox = kSuper * kBlock;
  const Eigen::Vector3i supers = (n.array() + kSuperVox - 1) / kSuperVox;
  const int64_t num_supers = static_cast<int64_t>(supers.x()) * supers.y() * supers.z();
#pragma omp parallel num_threads(threads)
  {
    std::vector<Eigen::Vector3d> column(num_sensors);
#pragma omp for schedule(dynamic, 1)
    for (int64_t b = 0; b < num_supers; ++b) {
      const Eigen::Vector3i si(static_cast<int>(b / (int64_t{supers.y()} * supers.z())),
                               static_cast<int>((b / supers.z()) % supers.y()), static_cast<int>(b % supers.z()));
      const Eigen::Vector3i s_lo = si * kSuperVox;
      const Eigen::Vector3i s_hi = (s_lo.array() + kSuperVox).min(n.array());
      if (carved_by_one_sensor(s_lo, s_hi)) continue;
      for (int bx = s_lo.x(); bx < s_hi.x(); bx += kBlock) {
        for (int by = s_lo.y(); by < s_hi.y(); by += kBlock) {
          for (int bz = s_lo.z(); bz < s_hi.z(); bz += kBlock) {
            const Eigen::Vector3i lo(bx, by, bz);
            const Eigen::Vector3i hi = (lo.array() + kBlock).min(s_hi.array());
            if (!carved_by_one_sensor(lo, hi)) carve_voxels(lo, hi, column);
          }
        }
      }
    }
  }

  result.indices = OccupiedIndices(result.occupancy, n, threads);
  return result;
}

int32_t* AppendOccupiedOfColumn(const uint8_t* column, int nz, int ix, int iy, int32_t* out) {
  int z = 0;
  for (; z + 8 <= nz; z += 8) {
    uint64_t word;
    std::memcpy(&word, column + z, 8);
    if (word == 0) continue;
    // Bit 7 of each byte set where the byte is nonzero (no carry crosses a byte).
    uint64_t set = (word | ((word & 0x7f7f7f7f7f7f7f7fULL) + 0x7f7f7f7f7f7f7f7fULL)) & 0x8080808080808080ULL;
    while (set != 0) {
      // Little-endian: byte k of the word is voxel z + k.
      *out++ = ix;
      *out++ = iy;
      *out++ = z + (__builtin_ctzll(set) >> 3);
      set &= set - 1;
    }
  }
  for (; z < nz; ++z) {
    if (column[z]) {
      *out++ = ix;
      *out++ = iy;
      *out++ = z;
    }
  }
  return out;
}

std::vector<int32_t> OccupiedIndices(const std::vector<uint8_t>& occupancy, const Eigen::Vector3i& n, int threads) {
  VOXMOCAP_CHECK(n.minCoeff() >= 0 && static_cast<int64_t>(occupancy.size()) == int64_t{n.x()} * n.y() * n.z(),
                 "occupied_indices: " << occupancy.size() << " bytes for a grid of " << n.transpose());
  threads = ResolveThreads(std::max(threads, 0), "occupied_indices: threads");
  // Count per x slab, then fill each slab's stretch column by column.
  std::vector<int64_t> slab_start(n.x() + 1, 0);
  const int64_t slab = int64_t{n.y()} * n.z();
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int ix = 0; ix < n.x(); ++ix) {
    const uint8_t* o = occupancy.data() + ix * slab;
    slab_start[ix + 1] = std::count_if(o, o + slab, [](uint8_t v) { return v != 0; });
  }
  for (int ix = 0; ix < n.x(); ++ix) slab_start[ix + 1] += slab_start[ix];
  std::vector<int32_t> indices(3 * slab_start[n.x()]);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int ix = 0; ix < n.x(); ++ix) {
    if (slab_start[ix + 1] == slab_start[ix]) continue;
    int32_t* out = indices.data() + 3 * slab_start[ix];
    for (int iy = 0; iy < n.y(); ++iy) {
      out = AppendOccupiedOfColumn(occupancy.data() + ix * slab + int64_t{iy} * n.z(), n.z(), ix, iy, out);
    }
  }
  return indices;
}

std::vector<float> OccupiedCentres(const CarveResult& carved) {
  std::vector<float> c(carved.indices.size());
  for (size_t i = 0; i < carved.indices.size(); i += 3) {
    const Eigen::Vector3d p = carved.grid.Centre(carved.indices[i], carved.indices[i + 1], carved.indices[i + 2]);
    c[i] = static_cast<float>(p.x());
    c[i + 1] = static_cast<float>(p.y());
    c[i + 2] = static_cast<float>(p.z());
  }
  return c;
}

std::vector<CarveResult> CarvePersons(const Rig& rig, const std::vector<SensorImages>& images,
                                      int num_persons, double voxel_size_m, double padding_m,
                                      const CarveConfig& config) {
  VOXMOCAP_CHECK(num_persons >= 0 && num_persons <= kMaxPersonLabel,
                 "carve_persons: num_persons must be in 0.." << kMaxPersonLabel << ", got " << num_persons);
  carve_detail::CheckInputs(rig, images, 1, GridSpec{Eigen::Vector3d::Zero(), {1, 1, 1}, voxel_size_m}, config);
  std::vector<CarveResult> results(num_persons);
  // Each person's extent from bands of rows of every sensor, shared between the cores (three
  // sensors on two cores would leave one idle); the box needs no points kept. CheckInputs
  // above has checked every image's size, so nothing in the parallel region throws.
  constexpr int kBands = 8;
  const int num_sensors = static_cast<int>(rig.sensors.size());
  const int threads = ResolveThreads(config.num_threads, "carve.num_threads");
  for (int person = 1; person <= num_persons; ++person) {
    const Eigen::Vector3f none_lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
    std::vector<Eigen::Vector3f> lo(num_sensors * kBands, none_lo), hi(num_sensors * kBands, -none_lo);
    std::vector<int64_t> count(num_sensors * kBands, 0);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int task = 0; task < num_sensors * kBands; ++task) {
      const int s = task / kBands, band = task % kBands, h = rig.sensors[s].intrinsics.height;
      count[task] = GrowBackProjectedBox(rig.sensors[s], images[s].depth, &images[s].labels, person,
                                         h * band / kBands, h * (band + 1) / kBands, &lo[task], &hi[task]);
    }
    int64_t points = 0;
    Eigen::Vector3d box_lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), box_hi = -box_lo;
    for (int task = 0; task < num_sensors * kBands; ++task) {
      if (count[task] == 0) continue;
      points += count[task];
      box_lo = box_lo.cwiseMin(lo[task].cast<double>());
      box_hi = box_hi.cwiseMax(hi[task].cast<double>());
    }
    if (points == 0) continue;
    results[person - 1] = Carve(rig, images, person, GridAroundBox(box_lo, box_hi, voxel_size_m, padding_m), config);
    if (config.max_behind_surface_m > 0) {
      RemoveHiddenVolume(rig, images, config.max_behind_surface_m, threads, &results[person - 1]);
    }
  }
  return results;
}

}  // namespace voxmocap
