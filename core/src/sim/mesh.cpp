#include "furnigraph/sim/mesh.h"

#include <cmath>
#include <filesystem>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "furnigraph/error.h"

namespace fg::sim {

void TriangleMesh::append(const TriangleMesh& other) {
  const int base = int(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& t : other.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(base));
  if (other.part.size() == other.triangles.size())
    part.insert(part.end(), other.part.begin(), other.part.end());
  else
    part.insert(part.end(), other.triangles.size(), -1);
}

void TriangleMesh::appendPart(const TriangleMesh& other, int part_index) {
  const std::size_t first = triangles.size();
  append(other);
  std::fill(part.begin() + std::ptrdiff_t(first), part.end(), part_index);
}

void TriangleMesh::transform(const Eigen::Isometry3f& t) {
  for (auto& v : vertices) v = t * v;
}

Eigen::AlignedBox3f TriangleMesh::bounds() const {
  Eigen::AlignedBox3f b;
  for (const auto& v : vertices) b.extend(v);
  return b;
}

TriangleMesh makeBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  // Faces as quads (counter-clockwise seen from outside).
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  m.part.assign(m.triangles.size(), -1);
  return m;
}

TriangleMesh makeCylinder(const Eigen::Vector3f& base, float radius, float height, int segments) {
  TriangleMesh m;
  const int n = std::max(3, segments);
  for (int i = 0; i < n; ++i) {
    const float a = 2.0f * float(M_PI) * float(i) / float(n);
    const Eigen::Vector3f r(radius * std::cos(a), radius * std::sin(a), 0.0f);
    m.vertices.push_back(base + r);
    m.vertices.push_back(base + r + Eigen::Vector3f(0, 0, height));
  }
  const int bottom = int(m.vertices.size()), top = bottom + 1;
  m.vertices.push_back(base);
  m.vertices.push_back(base + Eigen::Vector3f(0, 0, height));
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * ((i + 1) % n);
    m.triangles.emplace_back(a, b, b + 1);
    m.triangles.emplace_back(a, b + 1, a + 1);
    m.triangles.emplace_back(bottom, b, a);
    m.triangles.emplace_back(top, a + 1, b + 1);
  }
  m.part.assign(m.triangles.size(), -1);
  return m;
}

TriangleMesh makeCushion(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float sag, int grid) {
  // The box without its top, plus a top grid that sags like a paraboloid.
  TriangleMesh m = makeBox(lo, hi);
  m.triangles.erase(m.triangles.begin() + 2, m.triangles.begin() + 4);  // top quad: face {4,5,7,6}
  m.part.resize(m.triangles.size());
  const int g = std::max(2, grid);
  const int base = int(m.vertices.size());
  for (int j = 0; j <= g; ++j)
    for (int i = 0; i <= g; ++i) {
      const float u = float(i) / float(g), v = float(j) / float(g);
      const float du = 2 * u - 1, dv = 2 * v - 1;
      const float z = hi.z() - sag * (1.0f - du * du) * (1.0f - dv * dv);
      m.vertices.emplace_back(lo.x() + u * (hi.x() - lo.x()), lo.y() + v * (hi.y() - lo.y()), z);
    }
  for (int j = 0; j < g; ++j)
    for (int i = 0; i < g; ++i) {
      const int a = base + j * (g + 1) + i, b = a + 1, c = a + g + 1, d = c + 1;
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(a, d, c);
    }
  m.part.assign(m.triangles.size(), -1);
  return m;
}

namespace {

/// The triangles of an assimp scene, turned by `rotation` in the file's frame, then z-up, scaled
/// to `size` (see loadMesh) with the base centre at the origin.
TriangleMesh fromScene(const aiScene* scene, const std::string& name, const Eigen::Vector3f& size, bool y_up,
                       const Eigen::Matrix3f& rotation) {
  TriangleMesh m;
  for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
    const aiMesh* am = scene->mMeshes[k];
    const int base = int(m.vertices.size());
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      const Eigen::Vector3f v = rotation * Eigen::Vector3f(am->mVertices[i].x, am->mVertices[i].y, am->mVertices[i].z);
      // y-up (x, y, z) -> z-up (x, -z, y); the model's front (+z) becomes -y.
      m.vertices.push_back(y_up ? Eigen::Vector3f(v.x(), -v.z(), v.y()) : v);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      m.triangles.emplace_back(base + int(face.mIndices[0]), base + int(face.mIndices[1]),
                               base + int(face.mIndices[2]));
    }
  }
  if (m.triangles.empty()) throw InputError(name, "the mesh has no triangles");
  m.part.assign(m.triangles.size(), -1);
  // Scale to the real size, base centre at the origin.
  const Eigen::AlignedBox3f b = m.bounds();
  const Eigen::Vector3f ext = b.sizes().cwiseMax(1e-9f);
  const Eigen::Vector3f scale = size.cwiseQuotient(ext);
  const Eigen::Vector3f centre(0.5f * (b.min().x() + b.max().x()), 0.5f * (b.min().y() + b.max().y()), b.min().z());
  for (auto& v : m.vertices) v = (v - centre).cwiseProduct(scale);
  return m;
}

constexpr unsigned kImportFlags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_PreTransformVertices | aiProcess_DropNormals | aiProcess_FindDegenerates |
                                  aiProcess_SortByPType;

}  // namespace

TriangleMesh loadMesh(const std::string& path, const Eigen::Vector3f& size, bool y_up) {
  if (!std::filesystem::is_regular_file(path)) throw InputError(path, "no such mesh file");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path, kImportFlags);
  if (!scene || !scene->mRootNode)
    throw InputError(path, std::string("cannot read the mesh: ") + importer.GetErrorString());
  return fromScene(scene, path, size, y_up, Eigen::Matrix3f::Identity());
}

TriangleMesh loadMeshFromMemory(const std::string& data, const std::string& name, const Eigen::Vector3f& size,
                                const Eigen::Matrix3f& rotation) {
  Assimp::Importer importer;
  std::string hint = std::filesystem::path(name).extension().string();
  if (!hint.empty()) hint.erase(0, 1);
  const aiScene* scene = importer.ReadFileFromMemory(data.data(), data.size(), kImportFlags, hint.c_str());
  if (!scene || !scene->mRootNode)
    throw InputError(name, std::string("cannot read the mesh: ") + importer.GetErrorString());
  return fromScene(scene, name, size, true, rotation);
}

}  // namespace fg::sim
