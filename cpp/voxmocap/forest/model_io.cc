#include "voxmocap/forest/model_io.h"

#include <array>
#include <cstring>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "voxmocap/core/check.h"
#include "voxmocap/core/file_util.h"

namespace voxmocap::forest {

namespace {

constexpr size_t kHeaderSize = 24;
constexpr uint32_t kMaxStringBytes = 1u << 24;

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

// Fixed-width little-endian writes, independent of the host's struct layout.
class Writer {
 public:
  void U8(uint8_t v) { bytes_.push_back(v); }
  void U32(uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  void U64(uint64_t v) {
    for (int i = 0; i < 8; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  void I32(int32_t v) { U32(static_cast<uint32_t>(v)); }
  void F32(float v) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    U32(u);
  }
  void F64(double v) {
    uint64_t u;
    std::memcpy(&u, &v, 8);
    U64(u);
  }
  void Str(const std::string& s) {
    U32(static_cast<uint32_t>(s.size()));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  std::vector<uint8_t>& bytes() { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

// Bounded reads: running past the end is a truncated file, never an out-of-bounds read.
class Reader {
 public:
  Reader(const uint8_t* data, size_t size) : p_(data), left_(size) {}
  size_t left() const { return left_; }
  void Need(uint64_t n, const char* what) const {
    VOXMOCAP_CHECK(n <= left_, "forest file: truncated (" << what << " needs " << n << " bytes, " << left_
                                                          << " left)");
  }
  uint8_t U8(const char* what) {
    Need(1, what);
    --left_;
    return *p_++;
  }
  uint32_t U32(const char* what) {
    Need(4, what);
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(p_[i]) << (8 * i);
    p_ += 4;
    left_ -= 4;
    return v;
  }
  uint64_t U64(const char* what) {
    const uint64_t lo = U32(what);
    const uint64_t hi = U32(what);
    return lo | (hi << 32);
  }
  int32_t I32(const char* what) { return static_cast<int32_t>(U32(what)); }
  float F32(const char* what) {
    const uint32_t u = U32(what);
    float v;
    std::memcpy(&v, &u, 4);
    return v;
  }
  double F64(const char* what) {
    const uint64_t u = U64(what);
    double v;
    std::memcpy(&v, &u, 8);
    return v;
  }
  std::string Str(const char* what) {
    const uint32_t n = U32(what);
    VOXMOCAP_CHECK(n <= kMaxStringBytes, "forest file: " << what << " is " << n << " bytes long");
    Need(n, what);
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    left_ -= n;
    return s;
  }

 private:
  const uint8_t* p_;
  size_t left_;
};

void CheckJsonObject(const std::string& text, const char* what) {
  bool object = false;
  try {
    object = nlohmann::json::parse(text).is_object();
  } catch (const nlohmann::json::exception& e) {
    VOXMOCAP_CHECK(false, "forest file: " << what << " is not valid JSON (" << e.what() << ")");
  }
  VOXMOCAP_CHECK(object, "forest file: " << what << " is not a JSON object");
}

}  // namespace

uint32_t Crc32(const uint8_t* data, size_t size) {
  static const std::array<uint32_t, 256> table = MakeCrcTable();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::vector<uint8_t> SerializeForest(const Forest& f) {
  f.Validate();
  for (const auto* s : {&f.part_table_json, &f.training_config_json, &f.provenance_json}) {
    VOXMOCAP_CHECK(s->size() <= kMaxStringBytes, "forest: metadata string longer than " << kMaxStringBytes);
  }
  CheckJsonObject(f.training_config_json, "training configuration");
  CheckJsonObject(f.provenance_json, "provenance");
  Writer w;
  w.U32(static_cast<uint32_t>(f.feature_kind));
  w.I32(f.window_vox);
  w.F64(f.voxel_size_m);
  w.I32(f.num_classes);
  w.I32(f.num_bins);
  w.I32(f.params_per_node);
  if (f.feature_kind == FeatureKind::kDepthPixel) {
    w.F64(f.pixel_max_offset_px_m);
    w.F64(f.pixel_background_m);
  }
  w.Str(f.part_table_json);
  w.Str(f.training_config_json);
  w.Str(f.provenance_json);
  w.U32(static_cast<uint32_t>(f.trees.size()));
  for (const Tree& t : f.trees) {
    w.U32(static_cast<uint32_t>(t.nodes.size()));
    w.U32(static_cast<uint32_t>(t.NumLeaves(f.num_classes)));
    for (size_t i = 0; i < t.nodes.size(); ++i) {
      const Node& n = t.nodes[i];
      w.I32(n.left);
      w.I32(n.leaf);
      w.U32(n.left_bins);
      w.U8(n.test);
      for (int k = 0; k < f.params_per_node; ++k) w.F32(t.params[i * f.params_per_node + k]);
    }
    for (float p : t.leaf_posteriors) w.F32(p);
  }
  const std::vector<uint8_t>& payload = w.bytes();
  Writer out;
  out.bytes().insert(out.bytes().end(), std::begin(kForestMagic), std::end(kForestMagic));
  out.U32(kForestFormatVersion);
  out.U64(payload.size());
  out.U32(Crc32(payload.data(), payload.size()));
  out.bytes().insert(out.bytes().end(), payload.begin(), payload.end());
  return std::move(out.bytes());
}

Forest DeserializeForest(const uint8_t* data, size_t size) {
  VOXMOCAP_CHECK(data != nullptr || size == 0, "forest file: no data");
  VOXMOCAP_CHECK(size >= sizeof(kForestMagic) && std::memcmp(data, kForestMagic, sizeof(kForestMagic)) == 0,
                 "forest file: not a voxmocap forest (bad magic number)");
  Reader header(data + sizeof(kForestMagic), size - sizeof(kForestMagic));
  const uint32_t version = header.U32("format version");
  VOXMOCAP_CHECK(version == kForestFormatVersion, "forest file: format version " << version << ", this build reads "
                                                                                 << kForestFormatVersion);
  const uint64_t payload_size = header.U64("payload size");
  const uint32_t crc = header.U32("checksum");
  VOXMOCAP_CHECK(payload_size == size - kHeaderSize,
                 "forest file: " << (payload_size > size - kHeaderSize ? "truncated" : "trailing bytes") << " (header says "
                                 << payload_size << " payload bytes, file has " << size - kHeaderSize << ")");
  const uint8_t* payload = data + kHeaderSize;
  VOXMOCAP_CHECK(Crc32(payload, payload_size) == crc, "forest file: corrupted (checksum mismatch)");

  Reader r(payload, payload_size);
  Forest f;
  f.feature_kind = static_cast<FeatureKind>(r.U32("feature kind"));
  f.window_vox = r.I32("window");
  f.voxel_size_m = r.F64("voxel size");
  f.num_classes = r.I32("number of classes");
  f.num_bins = r.I32("number of bins");
  f.params_per_node = r.I32("parameters per node");
  if (f.feature_kind == FeatureKind::kDepthPixel) {
    f.pixel_max_offset_px_m = r.F64("pixel offset bound");
    f.pixel_background_m = r.F64("pixel background depth");
  }
  // Bound the sizes before they multiply into allocations; Validate checks them fully.
  VOXMOCAP_CHECK(f.num_classes >= 1 && f.num_classes <= 256, "forest file: " << f.num_classes << " classes");
  VOXMOCAP_CHECK(f.params_per_node >= 0 && f.params_per_node <= 64, "forest file: " << f.params_per_node
                                                                                    << " parameters per node");
  f.part_table_json = r.Str("part table");
  f.training_config_json = r.Str("training configuration");
  f.provenance_json = r.Str("provenance");
  CheckJsonObject(f.part_table_json, "part table");
  CheckJsonObject(f.training_config_json, "training configuration");
  CheckJsonObject(f.provenance_json, "provenance");
  const uint32_t num_trees = r.U32("number of trees");
  VOXMOCAP_CHECK(num_trees >= 1 && num_trees <= static_cast<uint32_t>(kMaxTrees),
                 "forest file: " << num_trees << " trees");
  const uint64_t node_bytes = 13 + 4ull * f.params_per_node;
  f.trees.resize(num_trees);
  for (uint32_t t = 0; t < num_trees; ++t) {
    Tree& tree = f.trees[t];
    const uint32_t num_nodes = r.U32("number of nodes");
    const uint32_t num_leaves = r.U32("number of leaves");
    r.Need(num_nodes * node_bytes + 4ull * num_leaves * f.num_classes, "tree");
    tree.nodes.resize(num_nodes);
    tree.params.resize(static_cast<size_t>(num_nodes) * f.params_per_node);
    for (uint32_t i = 0; i < num_nodes; ++i) {
      Node& n = tree.nodes[i];
      n.left = r.I32("node");
      n.leaf = r.I32("node");
      n.left_bins = r.U32("node");
      n.test = r.U8("node");
      for (int k = 0; k < f.params_per_node; ++k) tree.params[static_cast<size_t>(i) * f.params_per_node + k] = r.F32("node");
    }
    tree.leaf_posteriors.resize(static_cast<size_t>(num_leaves) * f.num_classes);
    for (float& p : tree.leaf_posteriors) p = r.F32("posterior");
  }
  VOXMOCAP_CHECK(r.left() == 0, "forest file: " << r.left() << " unexplained bytes after the trees");
  try {
    f.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("forest file: invalid model: ") + e.what());
  }
  return f;
}

void SaveForest(const Forest& forest, const std::string& path) {
  const std::vector<uint8_t> bytes = SerializeForest(forest);
  WriteFileAtomically(path, bytes.data(), bytes.size(), "save forest");
}

Forest LoadForest(const std::string& path) {
  const std::string bytes = ReadFileLimited(path, kMaxForestFileBytes, "load forest");
  try {
    return DeserializeForest(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

}  // namespace voxmocap::forest
