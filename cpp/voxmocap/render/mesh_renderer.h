// Z-buffer rasterisation of triangle meshes (posed bodies) into a sensor, over a
// pre-rendered static background (the room). Gives what the studio needs per sensor:
// depth, the body-part label of every pixel and which object (person) it shows.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "voxmocap/core/rig.h"

namespace voxmocap {

// A triangle mesh in world coordinates (metres). Views: the caller owns the arrays.
struct MeshView {
  const float* vertices_m = nullptr;  // num_vertices x 3
  int num_vertices = 0;
  const int32_t* faces = nullptr;     // num_faces x 3 vertex indices
  int num_faces = 0;
  const uint8_t* face_parts = nullptr;  // num_faces body-part ids (or nullptr: part 0)
  uint8_t object_id = 1;                // written to the object image (0 = background)
};

struct RenderedImages {
  int width = 0, height = 0;
  std::vector<uint16_t> depth_mm;   // 0 = no surface within range
  std::vector<uint8_t> parts;       // body part per pixel, 0 where no mesh
  std::vector<uint8_t> object_ids;  // mesh object id, or the background's id
};

// Renders the meshes over the background (depth_mm and object ids of the static scene,
// or nullptr for empty). A pixel shows the nearest surface at its centre; depth is
// along the optical axis, interpolated perspective-correctly; mesh surfaces beyond
// max_range_m are not drawn (the background is taken as given). One thread; see
// RenderMeshesRig for the cores. Throws std::invalid_argument on malformed meshes.
RenderedImages RenderMeshes(const Sensor& sensor, const std::vector<MeshView>& meshes,
                            const uint16_t* background_depth_mm, const uint8_t* background_ids,
                            double max_range_m = 10.0);

// Every sensor of the rig, the sensors shared between the cores.
std::vector<RenderedImages> RenderMeshesRig(const Rig& rig, const std::vector<MeshView>& meshes,
                                            const std::vector<const uint16_t*>& background_depth_mm,
                                            const std::vector<const uint8_t*>& background_ids,
                                            double max_range_m = 10.0);

// Checks a mesh once (indices in range, finite vertices) so per-sensor renders need not.
void ValidateMesh(const MeshView& mesh);

}  // namespace voxmocap
