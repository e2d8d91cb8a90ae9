// Triangle-mesh files for scene shapes: Wavefront OBJ (through tinyobjloader; polygons are
// triangulated, vn normals kept when every face has them, materials ignored) and PLY
// (a strict reader of ascii, binary_little_endian and binary_big_endian: element "vertex"
// with x y z and optional nx ny nz, element "face" with a list "vertex_indices" or
// "vertex_index"; other elements and properties are skipped). Errors name the file and the
// line, vertex or face at fault.
#pragma once
#include <string>

#include "scene/shapes.h"

namespace vp {

// Larger mesh files are refused (read_text_file), so that a wrong path cannot fill the memory.
constexpr size_t kMaxMeshFileBytes = size_t(1) << 30;

TriangleMesh load_obj(const std::string &path);
TriangleMesh load_ply(const std::string &path);
// By extension (.obj or .ply, case-insensitive).
TriangleMesh load_mesh(const std::string &path);

}  // namespace vp
