// Triangle meshes for the simulator: primitives (boxes, cylinders, a curved slab) and real
// furniture meshes loaded through assimp (OBJ/PLY/STL/OFF).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace fg::sim {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<int> part;  ///< per triangle: index of the Part it belongs to (-1 = none)

  void append(const TriangleMesh& other);
  /// Appends `other` with every triangle assigned to `part_index`.
  void appendPart(const TriangleMesh& other, int part_index);
  void transform(const Eigen::Isometry3f& t);
  Eigen::AlignedBox3f bounds() const;
  std::size_t size() const { return triangles.size(); }
};

/// An axis-aligned box (12 triangles, outward normals).
TriangleMesh makeBox(const Eigen::Vector3f& min, const Eigen::Vector3f& max);
/// A vertical cylinder standing on `base` (centre of its bottom disc).
TriangleMesh makeCylinder(const Eigen::Vector3f& base, float radius, float height, int segments = 16);
/// A box whose top face sags by `sag` metres in the middle (a couch cushion, a mattress).
TriangleMesh makeCushion(const Eigen::Vector3f& min, const Eigen::Vector3f& max, float sag, int grid = 12);

/// Loads a mesh file through assimp (polygons triangulated), scales it to `size` (width along
/// its x, depth along its z, height along its y when `y_up`, as Sweet Home 3D's catalog gives
/// them), turns it z-up and puts its base centre at the origin. Throws InputError.
TriangleMesh loadMesh(const std::string& path, const Eigen::Vector3f& size, bool y_up = true);

/// The same for a y-up mesh file held in memory (`name`'s extension tells its format; `name`
/// labels errors), turned by `rotation` in its own frame first (Sweet Home 3D's modelRotation).
/// A material library it refers to is not read: the simulator colours objects itself.
TriangleMesh loadMeshFromMemory(const std::string& data, const std::string& name, const Eigen::Vector3f& size,
                                const Eigen::Matrix3f& rotation);

}  // namespace fg::sim
