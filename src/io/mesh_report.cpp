#include "coverpath/io/mesh_report.h"

#include "../core/detail/union_find.h"

#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <numeric>

namespace coverpath {
namespace {

bool has_repeated_corner(const FacesView& faces, std::int32_t f) {
  return faces(f, 0) == faces(f, 1) || faces(f, 1) == faces(f, 2) || faces(f, 0) == faces(f, 2);
}

// Number of fans around vertex v: groups of its incident faces connected
// through edges (v, w). `scratch` is reused between calls.
int count_fans(const TriMesh& mesh, std::int32_t v,
               std::vector<std::pair<std::int32_t, std::int32_t>>& scratch,
               std::vector<std::int32_t>& parent) {
  const auto incident = mesh.vertex_faces().row(v);
  const auto d = static_cast<std::int32_t>(incident.size());
  if (d <= 1) return d;
  scratch.clear();
  for (std::int32_t i = 0; i < d; ++i) {
    const std::int32_t f = incident[i];
    for (int k = 0; k < 3; ++k) {
      const std::int32_t w = mesh.faces()(f, k);
      if (w != v) scratch.emplace_back(w, i);
    }
  }
  std::sort(scratch.begin(), scratch.end());
  parent.resize(static_cast<std::size_t>(d));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  int groups = d;
  for (std::size_t j = 1; j < scratch.size(); ++j) {
    if (scratch[j].first != scratch[j - 1].first) continue;
    const std::int32_t a = find(scratch[j].second);
    const std::int32_t b = find(scratch[j - 1].second);
    if (a != b) {
      parent[a] = b;
      --groups;
    }
  }
  return groups;
}

// Tries to give every face a flip bit so that all two-face edges are traversed
// in opposite directions; fails on a non-orientable surface.
bool is_orientable(const TriMesh& mesh) {
  const FacesView faces = mesh.faces();
  std::vector<signed char> flip(static_cast<std::size_t>(mesh.num_faces()), -1);
  std::vector<std::int32_t> stack;
  // Direction of edge k of face f as stored (+1 when from the smaller vertex).
  auto direction = [&](std::int32_t f, int k) { return faces(f, k) < faces(f, (k + 1) % 3) ? 1 : -1; };
  for (std::int32_t seed = 0; seed < mesh.num_faces(); ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    stack.push_back(seed);
    while (!stack.empty()) {
      const std::int32_t f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const std::int32_t g = mesh.face_neighbors()(f, k);
        if (g < 0) continue;
        int j = 0;
        while (j < 3 && !(mesh.face_neighbors()(g, j) == f && mesh.face_edges()(g, j) == mesh.face_edges()(f, k))) ++j;
        if (j == 3) continue;
        const int df = direction(f, k) * (flip[f] ? -1 : 1);
        // g must traverse the shared edge opposite to f.
        const signed char want = static_cast<signed char>(direction(g, j) == df ? 1 : 0);
        if (flip[g] < 0) {
          flip[g] = want;
          stack.push_back(g);
        } else if (flip[g] != want) {
          return false;
        }
      }
    }
  }
  return true;
}

}  // namespace

std::vector<std::vector<std::int32_t>> connected_components(const TriMesh& mesh) {
  detail::UnionFind sets(mesh.num_vertices());
  const FacesView faces = mesh.faces();
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    sets.unite(faces(f, 0), faces(f, 1));
    sets.unite(faces(f, 0), faces(f, 2));
  }
  std::vector<std::int32_t> root_to_component(static_cast<std::size_t>(mesh.num_vertices()), -1);
  std::vector<std::vector<std::int32_t>> components;
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    std::int32_t& c = root_to_component[sets.find(faces(f, 0))];
    if (c < 0) {
      c = static_cast<std::int32_t>(components.size());
      components.emplace_back();
    }
    components[c].push_back(f);
  }
  // Components were created in order of their smallest face: a stable sort by
  // size keeps that as the tie-break.
  std::stable_sort(components.begin(), components.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return components;
}

std::vector<bool> degenerate_faces(const TriMesh& mesh) {
  const double d = mesh.diagonal();
  const double zero_area = 1e-14 * d * d;
  std::vector<bool> out(static_cast<std::size_t>(mesh.num_faces()));
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    out[f] = has_repeated_corner(mesh.faces(), f) || mesh.face_areas()[f] <= zero_area;
  }
  return out;
}

std::vector<bool> duplicate_faces(const TriMesh& mesh) {
  const std::int32_t nf = mesh.num_faces();
  std::vector<std::pair<std::array<std::int32_t, 3>, std::int32_t>> keys(static_cast<std::size_t>(nf));
  for (std::int32_t f = 0; f < nf; ++f) {
    std::array<std::int32_t, 3> k{mesh.faces()(f, 0), mesh.faces()(f, 1), mesh.faces()(f, 2)};
    std::sort(k.begin(), k.end());
    keys[f] = {k, f};
  }
  tbb::parallel_sort(keys.begin(), keys.end());
  std::vector<bool> out(static_cast<std::size_t>(nf), false);
  for (std::size_t i = 1; i < keys.size(); ++i) {
    if (keys[i].first == keys[i - 1].first) out[keys[i].second] = true;
  }
  return out;
}

MeshReport analyze_mesh(const TriMesh& mesh) {
  MeshReport r;
  const FacesView faces = mesh.faces();
  const std::int32_t nv = mesh.num_vertices();
  const std::int32_t ne = mesh.num_edges();
  r.num_faces = mesh.num_faces();
  r.num_vertices = nv;
  r.num_edges = ne;
  r.total_area = mesh.total_area();
  if (!mesh.bounding_box().isEmpty()) {
    r.bbox_min = mesh.bounding_box().min();
    r.bbox_max = mesh.bounding_box().max();
  }
  r.bbox_diagonal = mesh.diagonal();

  std::int64_t referenced = 0;
  for (std::int32_t v = 0; v < nv; ++v) referenced += mesh.vertex_faces().row(v).empty() ? 0 : 1;
  r.num_unreferenced_vertices = nv - referenced;

  const auto components = connected_components(mesh);
  r.num_components = static_cast<std::int64_t>(components.size());
  r.largest_component_faces = components.empty() ? 0 : static_cast<std::int64_t>(components.front().size());

  // Edges: boundary, non-manifold, orientation.
  detail::UnionFind boundary_sets(nv);
  std::vector<char> on_boundary(static_cast<std::size_t>(nv), 0);
  for (std::int32_t e = 0; e < ne; ++e) {
    const auto n = mesh.edge_faces().row(e).size();
    if (n == 1) {
      ++r.num_boundary_edges;
      const std::int32_t a = mesh.edge_vertices()(e, 0), b = mesh.edge_vertices()(e, 1);
      boundary_sets.unite(a, b);
      on_boundary[a] = on_boundary[b] = 1;
    } else if (n > 2) {
      ++r.num_nonmanifold_edges;
    }
  }
  for (std::int32_t v = 0; v < nv; ++v) {
    if (on_boundary[v] && boundary_sets.find(v) == v) ++r.num_boundary_loops;
  }
  std::vector<signed char> direction(static_cast<std::size_t>(ne), 0);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t e = mesh.face_edges()(f, k);
      if (mesh.edge_faces().row(e).size() != 2) continue;
      direction[e] = static_cast<signed char>(direction[e] + (faces(f, k) < faces(f, (k + 1) % 3) ? 1 : -1));
    }
  }
  for (std::int32_t e = 0; e < ne; ++e) r.num_inconsistent_edges += (direction[e] == 2 || direction[e] == -2);
  r.consistently_oriented = r.num_inconsistent_edges == 0;
  r.orientable = r.consistently_oriented || is_orientable(mesh);

  r.num_nonmanifold_vertices = tbb::parallel_reduce(
      tbb::blocked_range<std::int32_t>(0, nv, 2048), std::int64_t{0},
      [&](const auto& range, std::int64_t count) {
        std::vector<std::pair<std::int32_t, std::int32_t>> scratch;
        std::vector<std::int32_t> parent;
        for (std::int32_t v = range.begin(); v != range.end(); ++v) {
          count += count_fans(mesh, v, scratch, parent) > 1 ? 1 : 0;
        }
        return count;
      },
      std::plus<>());

  const auto degenerate = degenerate_faces(mesh);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    r.num_degenerate_faces += degenerate[f];
    r.num_repeated_index_faces += has_repeated_corner(faces, f);
  }
  const auto duplicate = duplicate_faces(mesh);
  r.num_duplicate_faces = std::count(duplicate.begin(), duplicate.end(), true);

  r.closed = r.num_faces > 0 && r.num_boundary_edges == 0 && r.num_nonmanifold_edges == 0;
  r.manifold = r.num_nonmanifold_edges == 0 && r.num_nonmanifold_vertices == 0;
  r.euler_characteristic = referenced - ne + r.num_faces;
  if (r.closed && r.manifold && r.orientable && r.num_components == 1 &&
      r.num_repeated_index_faces == 0) {
    r.genus = (2 - r.euler_characteristic) / 2;
  }
  return r;
}

}  // namespace coverpath
