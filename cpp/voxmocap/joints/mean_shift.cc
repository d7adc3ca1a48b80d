#include "voxmocap/joints/mean_shift.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <unordered_map>

#include "voxmocap/core/check.h"

namespace voxmocap {

void MeanShiftConfig::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(start_radius_m) && start_radius_m > 0, "mean_shift.start_radius_m: must be > 0");
  VOXMOCAP_CHECK(std::isfinite(target_radius_m) && target_radius_m > 0 && target_radius_m <= start_radius_m,
                 "mean_shift.target_radius_m: must be in (0, start_radius_m]");
  VOXMOCAP_CHECK(shrink > 0 && shrink < 1, "mean_shift.shrink: must be in (0, 1), got " << shrink);
  VOXMOCAP_CHECK(min_density_ratio >= 0 && min_density_ratio <= 1, "mean_shift.min_density_ratio: must be in [0, 1]");
  VOXMOCAP_CHECK(max_iterations >= 1, "mean_shift.max_iterations: must be >= 1");
  VOXMOCAP_CHECK(tolerance_m > 0, "mean_shift.tolerance_m: must be > 0");
  VOXMOCAP_CHECK(min_weight >= 0, "mean_shift.min_weight: must be >= 0");
  VOXMOCAP_CHECK(min_support >= 0, "mean_shift.min_support: must be >= 0");
  VOXMOCAP_CHECK(std::isfinite(coarse_cell_m) && coarse_cell_m >= 0 && coarse_cell_m <= 1,
                 "mean_shift.coarse_cell_m: must be in [0, 1] m (0: no pooling), got " << coarse_cell_m);
  VOXMOCAP_CHECK(std::isfinite(coarse_min_radius_m) && coarse_min_radius_m >= 0,
                 "mean_shift.coarse_min_radius_m: must be >= 0, got " << coarse_min_radius_m);
}

namespace {

// The candidate cells of one joint, copied together (one array a coordinate) so that the
// iterations stream through memory.
struct Cloud {
  std::vector<double> x, y, z, w;
  size_t size() const { return w.size(); }
  void Add(const float* p, double weight) {
    x.push_back(p[0]);
    y.push_back(p[1]);
    z.push_back(p[2]);
    w.push_back(weight);
  }
  void Resize(size_t n) {
    x.resize(n);
    y.resize(n);
    z.resize(n);
    w.resize(n);
  }
};

struct CubeHash {
  size_t operator()(const std::array<int64_t, 3>& k) const {
    return std::hash<int64_t>()(k[0] * 73856093 ^ k[1] * 19349663 ^ k[2] * 83492791);
  }
};

// Whether a cell takes part in a joint's mean shift; `&`, not `&&`: no branch.
bool Usable(float weight, float min_weight) { return (weight >= min_weight) & (weight > 0); }

Cloud Gather(const float* points, const float* weights, int64_t n, float min_weight, const float* cell_voxels) {
  Cloud c;
  for (int64_t i = 0; i < n; ++i) {
    if (Usable(weights[i], min_weight)) c.Add(points + 3 * i, CellWeight(weights[i], cell_voxels, i));
  }
  return c;
}

// The posterior columns that feed a joint, in column order (which is part order), and the
// joint each feeds.
struct JointColumns {
  int count = 0;
  std::array<int, kNumParts> column{}, joint{};
};

// The joints a cell feeds (a bit each) and its weight for each. A joint's weight is the sum of
// its parts' posteriors added in part order from 0, so it is the same float as a per-joint
// sum. Bits rather than a branch a joint, which would mispredict.
uint32_t CellFeeds(const float* row, const JointColumns& feeds_from, float min_weight,
                   std::array<float, kNumJoints>* w) {
  w->fill(0.0f);
  for (int t = 0; t < feeds_from.count; ++t) (*w)[feeds_from.joint[t]] += row[feeds_from.column[t]];
  uint32_t feeds = 0;
  for (int j = 0; j < kNumJoints; ++j) feeds |= static_cast<uint32_t>(Usable((*w)[j], min_weight)) << j;
  return feeds;
}

// Every joint's cloud, in cell order, from one read of the cells: each core gathers its
// stretch of the cells into clouds of its own, appended in stretch order, so the clouds'
// order does not depend on the number of cores.
std::array<Cloud, kNumJoints> GatherJoints(const float* points, const float* posteriors, int64_t n, int columns,
                                           const JointColumns& feeds_from, float min_weight,
                                           const float* cell_voxels) {
  const int chunks = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(omp_get_max_threads(), n / 8192)));
  std::vector<std::array<Cloud, kNumJoints>> gathered(chunks);
#pragma omp parallel for num_threads(chunks) schedule(static, 1)
  for (int k = 0; k < chunks; ++k) {
    std::array<float, kNumJoints> w;
    std::array<Cloud, kNumJoints>& clouds = gathered[k];
    for (int64_t i = n * k / chunks; i < n * (k + 1) / chunks; ++i) {
      for (uint32_t feeds = CellFeeds(posteriors + i * columns, feeds_from, min_weight, &w); feeds != 0;
           feeds &= feeds - 1) {
        const int j = __builtin_ctz(feeds);
        clouds[j].Add(points + 3 * i, CellWeight(w[j], cell_voxels, i));
      }
    }
  }
  std::array<Cloud, kNumJoints> clouds = std::move(gathered[0]);
  for (int k = 1; k < chunks; ++k) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Cloud& more = gathered[k][j];
      clouds[j].x.insert(clouds[j].x.end(), more.x.begin(), more.x.end());
      clouds[j].y.insert(clouds[j].y.end(), more.y.begin(), more.y.end());
      clouds[j].z.insert(clouds[j].z.end(), more.z.begin(), more.z.end());
      clouds[j].w.insert(clouds[j].w.end(), more.w.begin(), more.w.end());
    }
  }
  return clouds;
}

// Squared distances of every cell to x, each computed as (dx^2 + dy^2) + dz^2 like Eigen's
// squaredNorm (the reference's), in a loop the compiler vectorises.
void SquaredDistances(const Cloud& c, const Eigen::Vector3d& x, std::vector<double>* d2) {
  d2->resize(c.size());
  double* out = d2->data();
  const double* cx = c.x.data();
  const double* cy = c.y.data();
  const double* cz = c.z.data();
  for (size_t i = 0; i < c.size(); ++i) {
    const double dx = cx[i] - x.x(), dy = cy[i] - x.y(), dz = cz[i] - x.z();
    out[i] = dx * dx + dy * dy + dz * dz;
  }
}

// One weighted mean-shift step with the Epanechnikov kernel (1 - d^2 / r^2) in the window:
// the new centre and the plain weight inside the window.
struct Step {
  Eigen::Vector3d centre;
  double kernel_weight, window_weight;
};

Step Shift(const Cloud& c, const Eigen::Vector3d& x, double r) {
  thread_local std::vector<double> d2;
  SquaredDistances(c, x, &d2);
  const double r2 = r * r;
  double sx = 0, sy = 0, sz = 0, ksum = 0, wsum = 0;
  // Branchless: about half the cells of a neighbourhood fall outside the window, in no
  // order a predictor can follow. An outside cell adds exact zeros (+0 to a sum that starts
  // at +0 changes no bit), so the sums are the same floats as when it is skipped.
  for (size_t i = 0; i < c.size(); ++i) {
    const bool inside = d2[i] < r2;
    const double k = inside ? c.w[i] * (1.0 - d2[i] / r2) : 0.0;
    sx += k * c.x[i];
    sy += k * c.y[i];
    sz += k * c.z[i];
    ksum += k;
    wsum += inside ? c.w[i] : 0.0;
  }
  return {ksum > 0 ? Eigen::Vector3d(sx / ksum, sy / ksum, sz / ksum) : x, ksum, wsum};
}

// The cells of a cloud that windows near a point can reach: those within reach_ of anchor_,
// in the cloud's order. A cell outside a window adds nothing to its sums, so a shift over
// this subset gives the same result, bit for bit, as over the whole cloud, at the cost of
// the subset. It is rebuilt when a window leaves it or has become much smaller than it.
class Neighbourhood {
 public:
  explicit Neighbourhood(const Cloud& all) : all_(all) {}

  const Cloud& Around(const Eigen::Vector3d& x, double r) {
    const double offset = built_ ? (x - anchor_).norm() : 0.0;
    if (built_ && offset + r <= reach_ && reach_ <= kTight * r) return near_;
    // Narrow the current subset in place when the new ball lies inside it; else start over.
    const bool inside = built_ && offset + kSlack * r <= reach_;
    const Cloud& from = inside ? near_ : all_;
    anchor_ = x;
    reach_ = kSlack * r;
    // Far more margin than rounding needs (1e-16 m here), so no cell of a window is lost.
    const double keep = reach_ + 1e-9;
    SquaredDistances(from, x, &d2_);
    if (!inside) near_.Resize(all_.size());
    size_t k = 0;
    for (size_t i = 0; i < from.size(); ++i) {
      if (d2_[i] > keep * keep) continue;
      near_.x[k] = from.x[i];
      near_.y[k] = from.y[i];
      near_.z[k] = from.z[i];
      near_.w[k] = from.w[i];
      ++k;
    }
    near_.Resize(k);
    built_ = true;
    return near_;
  }

 private:
  static constexpr double kSlack = 1.3;  // a new subset's reach, in windows (measured best of 1.2-1.5)
  static constexpr double kTight = 1.6;  // a subset wider than this many windows is rebuilt
  const Cloud& all_;
  Cloud near_;
  std::vector<double> d2_;
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero();
  double reach_ = 0.0;
  bool built_ = false;
};

// The lattice cube of a coordinate, as PoolCells computes it.
int64_t CubeOf(double v, double cell) { return static_cast<int64_t>(std::floor(v / cell)); }

// PoolCells on a gathered cloud. The cubes are looked up in a dense table over the cloud's
// bounding box (a body's cloud spans a few thousand cubes), or a hash table where that box
// would be far larger than the cloud (scattered points).
Cloud PoolCloud(const Cloud& c, double cell) {
  Cloud out;
  const size_t n = c.size();
  if (n == 0) return out;
  std::vector<int64_t> cx(n), cy(n), cz(n);
  int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
  for (size_t i = 0; i < n; ++i) {
    cx[i] = CubeOf(c.x[i], cell);
    cy[i] = CubeOf(c.y[i], cell);
    cz[i] = CubeOf(c.z[i], cell);
    lo[0] = std::min(lo[0], cx[i]), hi[0] = std::max(hi[0], cx[i]);
    lo[1] = std::min(lo[1], cy[i]), hi[1] = std::max(hi[1], cy[i]);
    lo[2] = std::min(lo[2], cz[i]), hi[2] = std::max(hi[2], cz[i]);
  }
  // Spans as doubles first: scattered points could overflow their product.
  const double cubes = (double(hi[0] - lo[0]) + 1) * (double(hi[1] - lo[1]) + 1) * (double(hi[2] - lo[2]) + 1);
  std::vector<double> sx, sy, sz, sw;
  auto add = [&](int32_t* slot, size_t i) {
    if (*slot < 0) {
      *slot = static_cast<int32_t>(sw.size());
      sx.push_back(0), sy.push_back(0), sz.push_back(0), sw.push_back(0);
    }
    sx[*slot] += c.w[i] * c.x[i];
    sy[*slot] += c.w[i] * c.y[i];
    sz[*slot] += c.w[i] * c.z[i];
    sw[*slot] += c.w[i];
  };
  if (cubes <= 8.0 * static_cast<double>(n) + 65536) {
    const int64_t ny = hi[1] - lo[1] + 1, nz = hi[2] - lo[2] + 1;
    std::vector<int32_t> table(static_cast<size_t>(cubes), -1);
    for (size_t i = 0; i < n; ++i) add(&table[((cx[i] - lo[0]) * ny + (cy[i] - lo[1])) * nz + (cz[i] - lo[2])], i);
  } else {
    std::unordered_map<std::array<int64_t, 3>, int32_t, CubeHash> table;
    for (size_t i = 0; i < n; ++i) add(&table.try_emplace({cx[i], cy[i], cz[i]}, -1).first->second, i);
  }
  out.Resize(sw.size());
  for (size_t k = 0; k < sw.size(); ++k) {
    out.x[k] = sx[k] / sw[k];
    out.y[k] = sy[k] / sw[k];
    out.z[k] = sz[k] / sw[k];
    out.w[k] = sw[k];
  }
  return out;
}

JointEstimate Run(const Cloud& c, const MeanShiftConfig& cfg) {
  JointEstimate out;
  double total = 0;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < c.size(); ++i) {
    total += c.w[i];
    x += c.w[i] * Eigen::Vector3d(c.x[i], c.y[i], c.z[i]);
  }
  if (total <= 0) return out;
  x /= total;  // the weighted barycentre, as in the paper's Figure 5
  const bool pools = cfg.coarse_cell_m > 0 && cfg.start_radius_m >= cfg.coarse_min_radius_m;
  const Cloud coarse = pools ? PoolCloud(c, cfg.coarse_cell_m) : Cloud{};
  Neighbourhood near(c), near_coarse(coarse);
  auto converge = [&](Eigen::Vector3d start, double r, double* window_weight) {
    Neighbourhood& cells = pools && r >= cfg.coarse_min_radius_m ? near_coarse : near;
    for (int it = 0; it < cfg.max_iterations; ++it) {
      const Step s = Shift(cells.Around(start, r), start, r);
      const bool done = (s.centre - start).norm() < cfg.tolerance_m;
      start = s.centre;
      if (done) break;
    }
    *window_weight = Shift(cells.Around(start, r), start, r).window_weight;
    return start;
  };
  double r = cfg.start_radius_m, weight = 0;
  x = converge(x, r, &weight);
  double density = weight / (r * r * r);
  while (r > cfg.target_radius_m) {
    const double r_next = std::max(cfg.target_radius_m, r * cfg.shrink);
    double w_next = 0;
    const Eigen::Vector3d x_next = converge(x, r_next, &w_next);
    const double d_next = w_next / (r_next * r_next * r_next);
    // Compactness dropped: the smaller window fell into a hole; keep the larger one.
    if (d_next < cfg.min_density_ratio * density) break;
    x = x_next;
    r = r_next;
    weight = w_next;
    density = d_next;
  }
  out.position_m = x;
  out.support = weight;
  out.confidence = weight / total;
  out.radius_m = r;
  out.found = weight >= cfg.min_support;
  if (!out.found) out.position_m.setConstant(std::numeric_limits<double>::quiet_NaN());
  return out;
}

}  // namespace

JointEstimate MeanShiftMode(const float* points, const float* weights, int64_t n, const MeanShiftConfig& cfg,
                            const float* cell_voxels) {
  cfg.Validate();
  VOXMOCAP_CHECK(n >= 0, "mean_shift: negative point count");
  return Run(Gather(points, weights, n, cfg.min_weight, cell_voxels), cfg);
}

namespace {

std::array<JointEstimate, kNumJoints> JointsOf(const std::array<Cloud, kNumJoints>& clouds, const MeanShiftConfig& cfg) {
  // Largest clouds first, so that the cores finish together.
  std::array<int, kNumJoints> order;
  for (int j = 0; j < kNumJoints; ++j) order[j] = j;
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return clouds[a].size() > clouds[b].size(); });
  std::array<JointEstimate, kNumJoints> out;
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < kNumJoints; ++k) out[order[k]] = Run(clouds[order[k]], cfg);
  return out;
}

}  // namespace

std::array<JointEstimate, kNumJoints> EstimateJoints(const float* points, const float* posteriors, int64_t n,
                                                     int num_parts, const MeanShiftConfig& cfg) {
  cfg.Validate();
  VOXMOCAP_CHECK(num_parts == kNumParts, "estimate_joints: posteriors have " << num_parts << " parts, the table has "
                                                                           << kNumParts);
  std::vector<int> parts(kNumParts);
  for (int p = 0; p < kNumParts; ++p) parts[p] = p;
  return EstimateJointsFromParts(points, posteriors, n, parts, cfg);
}

struct JointCells::Clouds {
  std::array<Cloud, kNumJoints> cloud;
  MeanShiftConfig config;
};

JointCells::JointCells() = default;
JointCells::~JointCells() = default;
JointCells::JointCells(JointCells&&) noexcept = default;
JointCells& JointCells::operator=(JointCells&&) noexcept = default;

JointEstimate JointCells::ModeWithinReach(int joint, const Eigen::Vector3d& from, double reach) const {
  VOXMOCAP_CHECK(joint >= 0 && joint < kNumJoints, "joint_cells: no joint " << joint);
  if (!clouds_) return {};
  const Cloud& all = clouds_->cloud[joint];
  // The cells hold the float points exactly (as doubles): the same float test as a scan of
  // the points would make.
  const float fx = static_cast<float>(from.x()), fy = static_cast<float>(from.y()), fz = static_cast<float>(from.z());
  const float r2 = static_cast<float>(reach * reach);
  Cloud near;
  for (size_t i = 0; i < all.size(); ++i) {
    const float dx = static_cast<float>(all.x[i]) - fx, dy = static_cast<float>(all.y[i]) - fy,
                dz = static_cast<float>(all.z[i]) - fz;
    if (!((dx * dx + dy * dy + dz * dz) < r2)) continue;
    near.x.push_back(all.x[i]);
    near.y.push_back(all.y[i]);
    near.z.push_back(all.z[i]);
    near.w.push_back(all.w[i]);
  }
  return Run(near, clouds_->config);
}

std::array<JointEstimate, kNumJoints> JointCells::Modes() const {
  if (!clouds_) return {};
  return JointsOf(clouds_->cloud, clouds_->config);
}

JointCells GatherJointCells(const float* points, const float* posteriors, int64_t n, const std::vector<int>& parts,
                            const MeanShiftConfig& cfg, const float* cell_voxels) {
  cfg.Validate();
  VOXMOCAP_CHECK(n >= 0, "estimate_joints: negative cell count");
  VOXMOCAP_CHECK(parts.size() <= static_cast<size_t>(kNumParts),
                 "estimate_joints: " << parts.size() << " parts, the table has " << kNumParts);
  JointColumns feeds_from;
  for (size_t c = 0; c < parts.size(); ++c) {
    VOXMOCAP_CHECK(parts[c] >= 0 && parts[c] < kNumParts && (c == 0 || parts[c] > parts[c - 1]),
                   "estimate_joints: parts must be increasing part ids below " << kNumParts);
    const int joint = kBodyParts[parts[c]].feeds_joint;
    if (joint < 0) continue;
    feeds_from.column[feeds_from.count] = static_cast<int>(c);
    feeds_from.joint[feeds_from.count++] = joint;
  }
  JointCells cells;
  cells.clouds_ = std::make_unique<JointCells::Clouds>();
  cells.clouds_->cloud =
      GatherJoints(points, posteriors, n, static_cast<int>(parts.size()), feeds_from, cfg.min_weight, cell_voxels);
  cells.clouds_->config = cfg;
  return cells;
}

std::array<JointEstimate, kNumJoints> EstimateJointsFromParts(const float* points, const float* posteriors, int64_t n,
                                                              const std::vector<int>& parts,
                                                              const MeanShiftConfig& cfg, JointCells* keep,
                                                              const float* cell_voxels) {
  JointCells cells = GatherJointCells(points, posteriors, n, parts, cfg, cell_voxels);
  const std::array<JointEstimate, kNumJoints> joints = cells.Modes();
  if (keep) *keep = std::move(cells);
  return joints;
}

void PoolCells(const float* points, const float* weights, int64_t n, float min_weight, double cell,
               std::vector<double>* pooled_xyz, std::vector<double>* pooled_weights) {
  VOXMOCAP_CHECK(n >= 0 && std::isfinite(cell) && cell > 0, "pool_cells: needs n >= 0 and a cell > 0");
  // Plainly: a map from cube to its slot, slots in the order of their first cell.
  std::map<std::array<int64_t, 3>, size_t> slot_of;
  std::vector<std::array<double, 4>> sums;  // w x, w y, w z, w
  for (int64_t i = 0; i < n; ++i) {
    if (!(weights[i] >= min_weight && weights[i] > 0)) continue;
    const double p[3] = {points[3 * i], points[3 * i + 1], points[3 * i + 2]};
    const std::array<int64_t, 3> cube = {CubeOf(p[0], cell), CubeOf(p[1], cell), CubeOf(p[2], cell)};
    const auto [it, added] = slot_of.try_emplace(cube, sums.size());
    if (added) sums.push_back({0, 0, 0, 0});
    std::array<double, 4>& s = sums[it->second];
    const double w = weights[i];
    for (int a = 0; a < 3; ++a) s[a] += w * p[a];
    s[3] += w;
  }
  pooled_xyz->clear();
  pooled_weights->clear();
  for (const auto& s : sums) {
    for (int a = 0; a < 3; ++a) pooled_xyz->push_back(s[a] / s[3]);
    pooled_weights->push_back(s[3]);
  }
}

JointEstimate MeanShiftModeReference(const float* points, const float* weights, int64_t n,
                                     const MeanShiftConfig& cfg) {
  cfg.Validate();
  // Straight from the definition, over every cell: weighted barycentre, then mean shift
  // at shrinking radii with the step-back rule.
  auto usable = [&](int64_t i) { return weights[i] >= cfg.min_weight && weights[i] > 0; };
  auto point = [&](int64_t i) { return Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]); };
  JointEstimate out;
  double total = 0;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (int64_t i = 0; i < n; ++i)
    if (usable(i)) {
      total += weights[i];
      x += double(weights[i]) * point(i);
    }
  if (total <= 0) return out;
  x /= total;
  // The windows that pool read the pooled cells (all usable) instead.
  std::vector<double> pooled_xyz, pooled_w;
  const bool pools = cfg.coarse_cell_m > 0 && cfg.start_radius_m >= cfg.coarse_min_radius_m;
  if (pools) PoolCells(points, weights, n, cfg.min_weight, cfg.coarse_cell_m, &pooled_xyz, &pooled_w);
  auto coarse = [&](double r) { return pools && r >= cfg.coarse_min_radius_m; };
  auto count = [&](double r) { return coarse(r) ? static_cast<int64_t>(pooled_w.size()) : n; };
  auto use = [&](double r, int64_t i) { return coarse(r) || usable(i); };
  auto at = [&](double r, int64_t i) {
    return coarse(r) ? Eigen::Vector3d(pooled_xyz[3 * i], pooled_xyz[3 * i + 1], pooled_xyz[3 * i + 2]) : point(i);
  };
  auto weight_of = [&](double r, int64_t i) { return coarse(r) ? pooled_w[i] : double(weights[i]); };
  auto in_window = [&](const Eigen::Vector3d& c, double r) {
    double w = 0;
    for (int64_t i = 0; i < count(r); ++i)
      if (use(r, i) && (at(r, i) - c).squaredNorm() < r * r) w += weight_of(r, i);
    return w;
  };
  auto converge = [&](Eigen::Vector3d c, double r) {
    for (int it = 0; it < cfg.max_iterations; ++it) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double ksum = 0;
      for (int64_t i = 0; i < count(r); ++i) {
        if (!use(r, i)) continue;
        const double d2 = (at(r, i) - c).squaredNorm();
        if (d2 >= r * r) continue;
        const double k = weight_of(r, i) * (1.0 - d2 / (r * r));
        sum += k * at(r, i);
        ksum += k;
      }
      const Eigen::Vector3d next = ksum > 0 ? Eigen::Vector3d(sum / ksum) : c;
      const bool done = (next - c).norm() < cfg.tolerance_m;
      c = next;
      if (done) break;
    }
    return c;
  };
  double r = cfg.start_radius_m;
  x = converge(x, r);
  double weight = in_window(x, r);
  double density = weight / (r * r * r);
  while (r > cfg.target_radius_m) {
    const double r_next = std::max(cfg.target_radius_m, r * cfg.shrink);
    const Eigen::Vector3d x_next = converge(x, r_next);
    const double w_next = in_window(x_next, r_next);
    const double d_next = w_next / (r_next * r_next * r_next);
    if (d_next < cfg.min_density_ratio * density) break;
    x = x_next;
    r = r_next;
    weight = w_next;
    density = d_next;
  }
  out.support = weight;
  out.confidence = weight / total;
  out.radius_m = r;
  out.found = weight >= cfg.min_support;
  out.position_m = out.found ? x : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  return out;
}

}  // namespace voxmocap
