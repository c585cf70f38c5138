#include "fixtures.h"

#include <assimp/Exporter.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace coverpath::test {
namespace fs = std::filesystem;

TriMesh make_cube(double s) {
  Vertices v(8, 3);
  for (int i = 0; i < 8; ++i) v.row(i) << s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1);
  Faces f(12, 3);
  f << 0, 2, 1, 1, 2, 3,  // z = 0, normal -z
      4, 5, 6, 5, 7, 6,   // z = s, +z
      0, 1, 4, 1, 5, 4,   // y = 0, -y
      2, 6, 3, 3, 6, 7,   // y = s, +y
      0, 4, 2, 2, 4, 6,   // x = 0, -x
      1, 3, 5, 3, 7, 5;   // x = s, +x
  return TriMesh(v, f);
}

TriMesh make_grid(int n, double s) { return make_rect_grid(n, n, s, s); }

TriMesh make_rect_grid(int nx, int ny, double sx, double sy) {
  Vertices v((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) v.row(j * (nx + 1) + i) << sx * i / nx, sy * j / ny, 0.0;
  Faces f(2 * nx * ny, 3);
  int t = 0;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      f.row(t++) << a, b, d;
      f.row(t++) << a, d, c;
    }
  }
  return TriMesh(v, f);
}

TriMesh make_deep_hole() {
  Vertices v(8, 3);
  v << 0, 0, 0, 0.01, 0, 0, 0.01, 0.01, 0, 0, 0.01, 0,  //
      0, 0, 0.08, 0.01, 0, 0.08, 0.01, 0.01, 0.08, 0, 0.01, 0.08;
  Faces f(10, 3);
  f << 0, 1, 2, 0, 2, 3,  // bottom, facing up
      0, 5, 1, 0, 4, 5,   // y = 0 wall, facing +y
      1, 6, 2, 1, 5, 6,   // x = 1 cm wall, facing -x
      2, 7, 3, 2, 6, 7,   // y = 1 cm wall, facing -y
      3, 4, 0, 3, 7, 4;   // x = 0 wall, facing +x
  return TriMesh(v, f);
}

TriMesh make_icosphere(int subdivisions, double r) {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> pts = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0}, {0, -1, p}, {0, 1, p},
                                      {0, -1, -p}, {0, 1, -p}, {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  for (auto& q : pts) q.normalize();
  std::vector<std::array<int, 3>> tris = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                          {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                          {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                          {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      pts.push_back((pts[a] + pts[b]).normalized());
      return mid[key] = static_cast<int>(pts.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (const auto& t : tris) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({t[1], bc, ab});
      next.push_back({t[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    tris = std::move(next);
  }
  Vertices v(static_cast<Eigen::Index>(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) v.row(static_cast<Eigen::Index>(i)) = r * pts[i].transpose();
  Faces f(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t i = 0; i < tris.size(); ++i) f.row(static_cast<Eigen::Index>(i)) << tris[i][0], tris[i][1], tris[i][2];
  return TriMesh(v, f);
}

SurfacePoint random_point(const TriMesh& mesh, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  SurfacePoint p;
  p.face = static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(mesh.num_faces()));
  double a = u(rng), b = u(rng);
  if (a + b > 1) {
    a = 1 - a;
    b = 1 - b;
  }
  p.barycentric = Eigen::Vector3d(1 - a - b, a, b);
  return p;
}

bool on_face(const TriMesh& mesh, std::int32_t f, const Eigen::Vector3d& p, double slack) {
  const Eigen::Vector3d a = mesh.vertex(mesh.faces()(f, 0)), b = mesh.vertex(mesh.faces()(f, 1)),
                        c = mesh.vertex(mesh.faces()(f, 2));
  const Eigen::Vector3d n = (b - a).cross(c - a);
  if (std::abs(n.normalized().dot(p - a)) > 1e-9 * mesh.diagonal()) return false;
  const double area2 = n.squaredNorm();
  const double u = (c - b).cross(p - b).dot(n) / area2, v = (a - c).cross(p - c).dot(n) / area2;
  return u >= -slack && v >= -slack && 1 - u - v >= -slack;
}

DefectMesh inject_defects(const TriMesh& clean, const Defects& defects) {
  std::mt19937_64 rng(defects.seed);
  std::vector<Eigen::Vector3d> vertices;
  for (std::int32_t v = 0; v < clean.num_vertices(); ++v) vertices.push_back(clean.vertex(v));
  std::vector<Eigen::Vector3i> faces;
  DefectMesh out;
  for (std::int32_t f = 0; f < clean.num_faces(); ++f) {
    faces.emplace_back(clean.faces().row(f).transpose());
    out.origin.push_back(f);
  }
  auto some = [&](double share) {
    std::vector<std::int32_t> all(static_cast<std::size_t>(clean.num_faces()));
    std::iota(all.begin(), all.end(), 0);
    std::shuffle(all.begin(), all.end(), rng);
    all.resize(static_cast<std::size_t>(share * clean.num_faces()));
    std::sort(all.begin(), all.end());
    return all;
  };
  for (const std::int32_t f : some(defects.duplicates)) {
    const auto c = clean.faces().row(f);
    faces.emplace_back(c[1], c[2], c[0]);
    out.origin.push_back(f);
  }
  for (const std::int32_t f : some(defects.fins)) {
    const auto c = clean.faces().row(f);
    const Eigen::Vector3d a = clean.vertex(c[0]), b = clean.vertex(c[1]);
    vertices.push_back(0.5 * (a + b) + 0.5 * (b - a).norm() * clean.normal(f));
    faces.emplace_back(c[0], c[1], static_cast<int>(vertices.size() - 1));
    out.origin.push_back(f);
  }
  for (const std::int32_t f : some(defects.slivers)) {
    const auto c = clean.faces().row(f);
    vertices.push_back(0.5 * (clean.vertex(c[1]) + clean.vertex(c[2])));
    faces.emplace_back(c[1], static_cast<int>(vertices.size() - 1), c[2]);
    out.origin.push_back(f);
  }
  Vertices v(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t k = 0; k < vertices.size(); ++k) v.row(static_cast<Eigen::Index>(k)) = vertices[k].transpose();
  Faces fs(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t k = 0; k < faces.size(); ++k) fs.row(static_cast<Eigen::Index>(k)) = faces[k].transpose();
  out.mesh = TriMesh(v, fs);
  return out;
}

TriMesh concatenate(const TriMesh& a, const TriMesh& b) {
  Vertices v(a.num_vertices() + b.num_vertices(), 3);
  v << a.vertices(), b.vertices();
  Faces f(a.num_faces() + b.num_faces(), 3);
  f << a.faces(), (b.faces().array() + a.num_vertices()).matrix();
  return TriMesh(v, f);
}

void write_stl_binary(const fs::path& path, const TriMesh& mesh, const std::string& header) {
  std::ofstream out(path, std::ios::binary);
  char head[80] = {};
  std::memcpy(head, header.data(), std::min<std::size_t>(80, header.size()));
  out.write(head, 80);
  const auto n = static_cast<std::uint32_t>(mesh.num_faces());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    float data[12];
    for (int k = 0; k < 3; ++k) data[k] = static_cast<float>(mesh.normal(f)[k]);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) data[3 + 3 * c + k] = static_cast<float>(mesh.vertices()(mesh.faces()(f, c), k));
    out.write(reinterpret_cast<const char*>(data), sizeof(data));
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

void write_stl_ascii(const fs::path& path, const TriMesh& mesh) {
  std::ofstream out(path);
  out.precision(17);
  out << "solid test\n";
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d n = mesh.normal(f);
    out << " facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\n  outer loop\n";
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d p = mesh.vertex(mesh.faces()(f, c));
      out << "   vertex " << p.x() << ' ' << p.y() << ' ' << p.z() << "\n";
    }
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid test\n";
}

void write_ply_ascii(const fs::path& path, const TriMesh& mesh) {
  std::ofstream out(path);
  out.precision(17);
  out << "ply\nformat ascii 1.0\nelement vertex " << mesh.num_vertices()
      << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << mesh.num_faces()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    out << mesh.vertices()(v, 0) << ' ' << mesh.vertices()(v, 1) << ' ' << mesh.vertices()(v, 2) << '\n';
  }
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    out << "3 " << mesh.faces()(f, 0) << ' ' << mesh.faces()(f, 1) << ' ' << mesh.faces()(f, 2) << '\n';
  }
}

void write_ply_binary(const fs::path& path, const TriMesh& mesh) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << mesh.num_vertices()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << mesh.num_faces()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k) {
      const auto x = static_cast<float>(mesh.vertices()(v, k));
      out.write(reinterpret_cast<const char*>(&x), 4);
    }
  }
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    const unsigned char three = 3;
    out.write(reinterpret_cast<const char*>(&three), 1);
    for (int k = 0; k < 3; ++k) {
      const std::int32_t i = mesh.faces()(f, k);
      out.write(reinterpret_cast<const char*>(&i), 4);
    }
  }
}

void write_obj(const fs::path& path, const TriMesh& mesh) {
  std::ofstream out(path);
  out.precision(17);
  out << "# coverpath test\n";
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    out << "v " << mesh.vertices()(v, 0) << ' ' << mesh.vertices()(v, 1) << ' ' << mesh.vertices()(v, 2) << '\n';
  }
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    out << "f " << mesh.faces()(f, 0) + 1 << ' ' << mesh.faces()(f, 1) + 1 << ' ' << mesh.faces()(f, 2) + 1 << '\n';
  }
}

void write_3mf(const std::filesystem::path& path, const TriMesh& mesh) {
  // Build a one-mesh scene and let Assimp's own exporter write the 3MF.
  aiScene scene;
  // Assimp's 3MF exporter writes the root's children only.
  scene.mRootNode = new aiNode();
  aiNode* part = new aiNode("part");
  part->mNumMeshes = 1;
  part->mMeshes = new unsigned[1]{0};
  scene.mRootNode->addChildren(1, &part);
  scene.mNumMeshes = 1;
  scene.mMeshes = new aiMesh*[1]{new aiMesh()};
  scene.mNumMaterials = 1;
  scene.mMaterials = new aiMaterial*[1]{new aiMaterial()};
  aiMesh* out = scene.mMeshes[0];
  out->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  out->mNumVertices = static_cast<unsigned>(mesh.num_vertices());
  out->mVertices = new aiVector3D[out->mNumVertices];
  for (unsigned i = 0; i < out->mNumVertices; ++i) {
    out->mVertices[i] = aiVector3D(static_cast<float>(mesh.vertices()(i, 0)), static_cast<float>(mesh.vertices()(i, 1)),
                                    static_cast<float>(mesh.vertices()(i, 2)));
  }
  out->mNumFaces = static_cast<unsigned>(mesh.num_faces());
  out->mFaces = new aiFace[out->mNumFaces];
  for (unsigned f = 0; f < out->mNumFaces; ++f) {
    out->mFaces[f].mNumIndices = 3;
    out->mFaces[f].mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k) out->mFaces[f].mIndices[k] = static_cast<unsigned>(mesh.faces()(f, k));
  }
  Assimp::Exporter exporter;
  if (exporter.Export(&scene, "3mf", path.string()) != AI_SUCCESS) {
    throw std::runtime_error("Assimp could not write " + path.string() + ": " + exporter.GetErrorString());
  }
}

void write_off(const fs::path& path, const TriMesh& mesh) {
  std::ofstream out(path);
  out.precision(17);
  out << "OFF\n" << mesh.num_vertices() << ' ' << mesh.num_faces() << " 0\n";
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    out << mesh.vertices()(v, 0) << ' ' << mesh.vertices()(v, 1) << ' ' << mesh.vertices()(v, 2) << '\n';
  }
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    out << "3 " << mesh.faces()(f, 0) << ' ' << mesh.faces()(f, 1) << ' ' << mesh.faces()(f, 2) << '\n';
  }
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TempDir::TempDir() {
  static std::mt19937_64 rng(std::random_device{}());
  for (;;) {
    path_ = fs::temp_directory_path() / ("coverpath-test-" + std::to_string(rng()));
    if (fs::create_directory(path_)) return;
  }
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
  fs::remove_all(path_, ec);
}

fs::path catalogue_dir() {
  const char* dir = std::getenv("COVERPATH_TEST_MESHES");
  const fs::path path = dir == nullptr ? fs::path() : fs::path(dir);
  // In CI a missing catalogue is a broken set-up, not a reason to skip: the
  // test that asked fails here, whatever it does next.
  const char* ci = std::getenv("CI");
  if (ci != nullptr && *ci != '\0') {
    if (path.empty()) {
      ADD_FAILURE() << "CI is set but COVERPATH_TEST_MESHES is not: .ci/run points it at ../shared/meshes";
    } else if (!fs::is_directory(path)) {
      ADD_FAILURE() << "CI is set but COVERPATH_TEST_MESHES=" << path << " is not a folder";
    }
  }
  return path;
}

std::vector<fs::path> catalogue_meshes(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string ext = entry.path().extension().string();
    if (ext == ".ply" || ext == ".stl" || ext == ".obj" || ext == ".off" || ext == ".3mf") out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

fs::path cli_path() { return COVERPATH_CLI_PATH; }

CliRun run_cli(const std::string& args, const TempDir& dir, const std::string& prefix) {
  const fs::path out = dir / ".stdout", err = dir / ".stderr";
  const std::string command =
      prefix + cli_path().string() + " " + args + " > " + out.string() + " 2> " + err.string() + " < /dev/null";
  const int status = std::system(command.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_text(out);
  r.err = read_text(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

}  // namespace coverpath::test
