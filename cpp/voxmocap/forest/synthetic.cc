#include "voxmocap/forest/synthetic.h"

#include <algorithm>
#include <cmath>

#include "voxmocap/forest/random.h"

namespace voxmocap::forest {

namespace {

double Uniform(SplitMix64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng.Next() >> 11) * (1.0 / 9007199254740992.0);
}

void Finish(SyntheticScene* s) {
  const Eigen::Vector3i& n = s->size_vox;
  for (int x = 0; x < n.x(); ++x) {
    for (int y = 0; y < n.y(); ++y) {
      for (int z = 0; z < n.z(); ++z) {
        if (s->occupancy[(static_cast<int64_t>(x) * n.y() + y) * n.z() + z]) {
          s->indices.insert(s->indices.end(), {x, y, z});
        }
      }
    }
  }
}

}  // namespace

SyntheticScene MakeBoxScene(uint64_t seed) {
  SplitMix64 rng(MixSeed(seed, 0xB0C5));
  SyntheticScene s;
  s.size_vox = {64, 40, 48};
  s.occupancy.assign(64 * 40 * 48, 0);
  std::vector<uint8_t> label(s.occupancy.size(), 0);
  for (int box = 0; box < 2; ++box) {
    // Each box in its own half along x, so boxes never touch.
    const int sx = static_cast<int>(rng.Between(10, 22)), sy = static_cast<int>(rng.Between(10, 26));
    const int sz = static_cast<int>(rng.Between(14, 36));
    const int x0 = box * 32 + static_cast<int>(rng.Between(3, 29 - sx));
    const int y0 = static_cast<int>(rng.Between(3, 37 - sy));
    const int z0 = static_cast<int>(rng.Between(3, 45 - sz));
    for (int x = x0; x < x0 + sx; ++x) {
      for (int y = y0; y < y0 + sy; ++y) {
        for (int z = z0; z < z0 + sz; ++z) {
          const int64_t i = (static_cast<int64_t>(x) * 40 + y) * 48 + z;
          s.occupancy[i] = 1;
          label[i] = z >= z0 + sz - 4 ? 1 : z < z0 + 4 ? 2 : x < x0 + 3 ? 3 : 4;
        }
      }
    }
  }
  Finish(&s);
  for (size_t k = 0; k < s.indices.size(); k += 3) {
    s.labels.push_back(label[(static_cast<int64_t>(s.indices[k]) * 40 + s.indices[k + 1]) * 48 + s.indices[k + 2]]);
  }
  return s;
}

SyntheticScene MakeBodyScene(uint64_t seed) {
  SplitMix64 rng(MixSeed(seed, 0xB0D7));
  SyntheticScene s;
  s.size_vox = {70, 90, 200};
  const Eigen::Vector3i& n = s.size_vox;
  s.occupancy.assign(static_cast<size_t>(n.prod()), 0);
  std::vector<uint8_t> label(s.occupancy.size(), 0);

  const double k = Uniform(rng, 0.9, 1.05);  // overall scale
  const double cx = 35 + Uniform(rng, -3, 3), cy = 45 + Uniform(rng, -3, 3);
  const double leg_len = 84 * k, torso_len = 56 * k, head_r = 11 * k;
  const double hip_z = 4 + leg_len, shoulder_z = hip_z + torso_len - 6 * k;
  struct Capsule {
    Eigen::Vector3d a, b;
    double r;
    uint8_t label;
  };
  std::vector<Capsule> limbs;
  // Arms: upper arm and forearm from the shoulder, abducted sideways and swung forwards.
  for (int side = 0; side < 2; ++side) {
    const double sgn = side == 0 ? -1.0 : 1.0;  // right is -y (the subject faces +x)
    const Eigen::Vector3d shoulder(cx, cy + sgn * 19 * k, shoulder_z);
    const double abduct = Uniform(rng, 0.1, 1.4), swing = Uniform(rng, -0.6, 0.6), bend = Uniform(rng, 0, 1.3);
    const Eigen::Vector3d up_dir(std::sin(swing) * std::cos(abduct), sgn * std::sin(abduct),
                                 -std::cos(abduct) * std::cos(swing));
    const Eigen::Vector3d elbow = shoulder + 28 * k * up_dir.normalized();
    Eigen::Vector3d fore_dir = up_dir.normalized() + Eigen::Vector3d(std::sin(bend), 0, std::sin(bend) * 0.3);
    const Eigen::Vector3d wrist = elbow + 26 * k * fore_dir.normalized();
    limbs.push_back({shoulder, elbow, 5.0 * k, static_cast<uint8_t>(side == 0 ? 4 : 6)});
    limbs.push_back({elbow, wrist, 4.2 * k, static_cast<uint8_t>(side == 0 ? 5 : 7)});
    // Legs: thigh and shin from the hip, spread and bent at the knee.
    const Eigen::Vector3d hip(cx, cy + sgn * 8.5 * k, hip_z);
    const double spread = Uniform(rng, 0, 0.35), lift = Uniform(rng, -0.3, 0.5), knee_bend = Uniform(rng, 0, 0.6);
    const Eigen::Vector3d thigh_dir(std::sin(lift), sgn * std::sin(spread), -std::cos(lift) * std::cos(spread));
    const Eigen::Vector3d knee = hip + 42 * k * thigh_dir.normalized();
    const Eigen::Vector3d shin_dir(std::sin(lift - knee_bend), sgn * std::sin(spread) * 0.5, -1);
    const Eigen::Vector3d ankle = knee + 40 * k * shin_dir.normalized();
    limbs.push_back({hip, knee, 7.5 * k, static_cast<uint8_t>(side == 0 ? 8 : 10)});
    limbs.push_back({knee, ankle, 5.5 * k, static_cast<uint8_t>(side == 0 ? 9 : 11)});
  }
  const Eigen::Vector3d head(cx, cy, hip_z + torso_len + head_r + 3 * k);
  for (int x = 0; x < n.x(); ++x) {
    for (int y = 0; y < n.y(); ++y) {
      for (int z = 0; z < n.z(); ++z) {
        const Eigen::Vector3d p(x + 0.5, y + 0.5, z + 0.5);
        uint8_t l = 0;
        // Torso: an elliptic cylinder, 10 deep, 17 wide; head: a sphere on a neck.
        const double ex = (p.x() - cx) / (10 * k), ey = (p.y() - cy) / (17 * k);
        if (ex * ex + ey * ey <= 1 && p.z() >= hip_z - 2 && p.z() <= hip_z + torso_len) {
          l = p.z() > hip_z + 0.5 * torso_len ? 2 : 3;
        } else if ((p - head).squaredNorm() <= head_r * head_r ||
                   (std::hypot(p.x() - cx, p.y() - cy) <= 5 * k && p.z() > hip_z + torso_len && p.z() < head.z())) {
          l = 1;
        } else {
          for (const Capsule& c : limbs) {
            const Eigen::Vector3d ab = c.b - c.a;
            const double t = std::clamp((p - c.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
            if ((p - (c.a + t * ab)).squaredNorm() <= c.r * c.r) {
              l = c.label;
              break;
            }
          }
        }
        if (l && z > 0 && x > 0 && y > 0 && x < n.x() - 1 && y < n.y() - 1 && z < n.z() - 1) {
          const int64_t i = (static_cast<int64_t>(x) * n.y() + y) * n.z() + z;
          s.occupancy[i] = 1;
          label[i] = l;
        }
      }
    }
  }
  Finish(&s);
  for (size_t q = 0; q < s.indices.size(); q += 3) {
    s.labels.push_back(
        label[(static_cast<int64_t>(s.indices[q]) * n.y() + s.indices[q + 1]) * n.z() + s.indices[q + 2]]);
  }
  return s;
}

}  // namespace voxmocap::forest
