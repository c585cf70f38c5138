// coverpath's own exact geodesic kernel (see wavefront_geodesic.h).
//
// A window is a piece of the distance field entering a face across one of
// its edges: every point of the window's interval is reached by a straight
// line (in the unfolding) from one (pseudo-)source. Popped in order of the
// least distance they carry, windows are pushed through their face onto its
// two other edges, and split at the face's third vertex. A window is dropped
// when one of its edge's vertices reaches even its farthest point sooner
// (Xin & Wang's filter; exact by the triangle inequality along the edge).
// Vertices where straight lines cannot pass on (saddles, boundary and
// non-manifold vertices) re-emit the field once they are settled.

#include "coverpath/geodesic/wavefront_geodesic.h"

#include "coverpath/core/exceptions.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numeric>
#include <string>

namespace coverpath {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A face is degenerate below this ratio of twice its area to its longest edge squared.
constexpr double kDegenerate = 1e-9;

double cross(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }
// std::hypot guards against overflow, which lengths on a part never reach, at several times the cost.
double distance2d(double x, double y) { return std::sqrt(x * x + y * y); }

}  // namespace

WavefrontGeodesic::Spare& WavefrontGeodesic::spare() {
  thread_local Spare buffers;
  return buffers;
}

WavefrontGeodesic::~WavefrontGeodesic() {
  // Kept up to some 150 MB of windows a thread; a bigger sweep's are freed.
  constexpr std::size_t kKeepWindows = std::size_t{1} << 21;
  Spare& s = spare();
  if (windows_.capacity() > s.windows.capacity() && windows_.capacity() <= kKeepWindows) {
    windows_.clear();
    s.windows.swap(windows_);
  }
  if (heap_.capacity() > s.heap.capacity() && heap_.capacity() <= kKeepWindows) {
    heap_.clear();
    s.heap.swap(heap_);
  }
}

WavefrontGeodesic::WavefrontGeodesic(const TriMesh& mesh, std::span<const std::int32_t> faces) : mesh_(&mesh) {
  windows_.swap(spare().windows);  // set_source clears them before a sweep
  heap_.swap(spare().heap);
  if (faces.empty()) {
    mesh_faces_.resize(static_cast<std::size_t>(mesh.num_faces()));
    std::iota(mesh_faces_.begin(), mesh_faces_.end(), 0);
  } else {
    mesh_faces_.assign(faces.begin(), faces.end());
    std::sort(mesh_faces_.begin(), mesh_faces_.end());
    mesh_faces_.erase(std::unique(mesh_faces_.begin(), mesh_faces_.end()), mesh_faces_.end());
    for (const std::int32_t f : mesh_faces_) {
      if (f < 0 || f >= mesh.num_faces()) {
        throw Error(ErrorKind::kInternal, "WavefrontGeodesic: face " + std::to_string(f) + " is not in the mesh");
      }
    }
  }
  const std::size_t nf = mesh_faces_.size();
  // Mesh ids to local ones, in the order first met: per thread, one array
  // the size of the mesh, cleared after each patch (no sort, no search).
  thread_local std::vector<std::int32_t> vertex_ids, edge_ids;
  if (vertex_ids.size() < static_cast<std::size_t>(mesh.num_vertices())) vertex_ids.resize(static_cast<std::size_t>(mesh.num_vertices()), -1);
  if (edge_ids.size() < static_cast<std::size_t>(mesh.num_edges())) edge_ids.resize(static_cast<std::size_t>(mesh.num_edges()), -1);
  std::vector<std::int32_t> mesh_edges;
  struct Clear {  // whatever happens, the arrays are left all -1
    const std::vector<std::int32_t>& vertices;
    const std::vector<std::int32_t>& edges;
    ~Clear() {
      for (const std::int32_t v : vertices) vertex_ids[static_cast<std::size_t>(v)] = -1;
      for (const std::int32_t e : edges) edge_ids[static_cast<std::size_t>(e)] = -1;
    }
  } clear{mesh_vertices_, mesh_edges};
  mesh_vertices_.reserve(nf + 16);
  mesh_edges.reserve(2 * nf + 16);
  auto local = [](std::vector<std::int32_t>& ids, std::vector<std::int32_t>& order, std::int32_t id) {
    std::int32_t& at = ids[static_cast<std::size_t>(id)];
    if (at < 0) {
      at = static_cast<std::int32_t>(order.size());
      order.push_back(id);
    }
    return at;
  };
  faces_.resize(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      faces_[f].v[k] = local(vertex_ids, mesh_vertices_, mesh.faces()(mesh_faces_[f], k));
      faces_[f].e[k] = local(edge_ids, mesh_edges, mesh.face_edges()(mesh_faces_[f], k));
    }
  }
  edges_.resize(mesh_edges.size());
  for (std::size_t e = 0; e < mesh_edges.size(); ++e) {
    const auto ev = mesh.edge_vertices().row(mesh_edges[e]);
    Edge& edge = edges_[e];
    edge.v[0] = vertex_ids[static_cast<std::size_t>(ev[0])];
    edge.v[1] = vertex_ids[static_cast<std::size_t>(ev[1])];
    edge.length = (mesh.vertex(ev[1]) - mesh.vertex(ev[0])).norm();
  }
  for (std::size_t f = 0; f < nf; ++f) {
    Face& face = faces_[f];
    double longest = 0.0;
    for (int k = 0; k < 3; ++k) longest = std::max(longest, edges_[static_cast<std::size_t>(face.e[k])].length);
    const bool flat = !(2.0 * mesh.face_areas()(mesh_faces_[f]) > kDegenerate * longest * longest);
    face.twin = flat ? -1 : static_cast<std::int32_t>(f);
    degenerate_ += flat;
  }
  // Each face's corner off each of its edges, in that edge's frame.
  for (Face& face : faces_) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d at = in_edge_frame(face.e[k], mesh.vertex(mesh_vertices_[face.v[(k + 2) % 3]]));
      face.apex[k][0] = at.x();
      face.apex[k][1] = at.y();
    }
  }
  // Duplicates: the same three vertices as an earlier face.
  std::vector<std::int32_t> by_corners(nf);
  std::iota(by_corners.begin(), by_corners.end(), 0);
  std::vector<std::array<std::int32_t, 3>> corners(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    corners[f] = {faces_[f].v[0], faces_[f].v[1], faces_[f].v[2]};
    std::sort(corners[f].begin(), corners[f].end());
  }
  std::stable_sort(by_corners.begin(), by_corners.end(),
                   [&](std::int32_t a, std::int32_t b) { return corners[a] < corners[b]; });
  for (std::size_t k = 1; k < nf; ++k) {
    const std::int32_t f = by_corners[k], first = by_corners[k - 1];
    if (faces_[f].twin < 0 || corners[f] != corners[first]) continue;
    faces_[f].twin = faces_[first].twin >= 0 ? faces_[first].twin : first;
    ++duplicates_;
  }
  // The faces that take part in the sweep, per edge and per vertex.
  auto active = [&](std::size_t f) { return faces_[f].twin == static_cast<std::int32_t>(f); };
  std::vector<std::int32_t> count(edges_.size() + 1, 0), vcount(mesh_vertices_.size() + 1, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    if (!active(f)) continue;
    for (int k = 0; k < 3; ++k) {
      ++count[static_cast<std::size_t>(faces_[f].e[k]) + 1];
      ++vcount[static_cast<std::size_t>(faces_[f].v[k]) + 1];
    }
  }
  std::partial_sum(count.begin(), count.end(), count.begin());
  std::partial_sum(vcount.begin(), vcount.end(), vcount.begin());
  edge_face_.resize(static_cast<std::size_t>(count.back()));
  vertex_faces_.resize(static_cast<std::size_t>(vcount.back()));
  vertex_face_offsets_ = vcount;
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    edges_[e].first_face = count[e];
    edges_[e].num_faces = 0;
  }
  std::vector<std::int32_t> vfill(vcount.begin(), vcount.end() - 1);
  for (std::size_t f = 0; f < nf; ++f) {
    if (!active(f)) continue;
    for (int k = 0; k < 3; ++k) {
      Edge& edge = edges_[static_cast<std::size_t>(faces_[f].e[k])];
      edge_face_[static_cast<std::size_t>(edge.first_face + edge.num_faces++)] = static_cast<std::int32_t>(f);
      vertex_faces_[static_cast<std::size_t>(vfill[static_cast<std::size_t>(faces_[f].v[k])]++)] = static_cast<std::int32_t>(f);
    }
  }
  // Which vertices re-emit: a saddle (more than 2π of angle around it), or
  // where the faces around it are not one closed fan (boundary, non-manifold).
  emits_.assign(mesh_vertices_.size(), 0);
  std::vector<double> angle(mesh_vertices_.size(), 0.0);
  for (std::size_t f = 0; f < nf; ++f) {
    if (!active(f)) continue;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = mesh.vertex(mesh_vertices_[faces_[f].v[k]]);
      const Eigen::Vector3d a = mesh.vertex(mesh_vertices_[faces_[f].v[(k + 1) % 3]]) - p;
      const Eigen::Vector3d b = mesh.vertex(mesh_vertices_[faces_[f].v[(k + 2) % 3]]) - p;
      angle[static_cast<std::size_t>(faces_[f].v[k])] += std::atan2(a.cross(b).norm(), a.dot(b));
    }
  }
  for (const Edge& edge : edges_) {
    if (edge.num_faces != 2) emits_[edge.v[0]] = emits_[edge.v[1]] = 1;
  }
  for (std::size_t v = 0; v < mesh_vertices_.size(); ++v) {
    if (angle[v] > 2.0 * M_PI - 1e-9) emits_[v] = 1;
  }
}

std::int32_t WavefrontGeodesic::local_face(std::int32_t mesh_face) const {
  const auto it = std::lower_bound(mesh_faces_.begin(), mesh_faces_.end(), mesh_face);
  return it != mesh_faces_.end() && *it == mesh_face ? static_cast<std::int32_t>(it - mesh_faces_.begin()) : -1;
}

std::int32_t WavefrontGeodesic::local_vertex(std::int32_t mesh_vertex) const {
  const auto it = std::find(mesh_vertices_.begin(), mesh_vertices_.end(), mesh_vertex);
  return it != mesh_vertices_.end() ? static_cast<std::int32_t>(it - mesh_vertices_.begin()) : -1;
}

bool WavefrontGeodesic::contains(std::int32_t face) const { return local_face(face) >= 0; }

std::int32_t WavefrontGeodesic::swept_face(std::int32_t mesh_face) const {
  const std::int32_t f = local_face(mesh_face);
  return f >= 0 && faces_[static_cast<std::size_t>(f)].twin >= 0 ? faces_[static_cast<std::size_t>(f)].twin : f;
}

bool WavefrontGeodesic::answered(double d) const { return d <= settled_ && std::isfinite(d); }

void WavefrontGeodesic::third_vertex(std::int32_t e, std::int32_t f, double& x, double& y, std::int32_t& local) const {
  const Face& face = faces_[static_cast<std::size_t>(f)];
  const int k = face.e[0] == e ? 0 : face.e[1] == e ? 1 : 2;
  local = face.v[(k + 2) % 3];
  x = face.apex[k][0];
  y = face.apex[k][1];
}

Eigen::Vector2d WavefrontGeodesic::in_edge_frame(std::int32_t e, const Eigen::Vector3d& p) const {
  const Edge& edge = edges_[static_cast<std::size_t>(e)];
  const Eigen::Vector3d a = mesh_->vertex(mesh_vertices_[edge.v[0]]);
  const Eigen::Vector3d u = (mesh_->vertex(mesh_vertices_[edge.v[1]]) - a) / edge.length;
  const double x = (p - a).dot(u);
  return {x, ((p - a) - x * u).norm()};
}

Eigen::Vector3d WavefrontGeodesic::on_edge(std::int32_t e, double x) const {
  const Edge& edge = edges_[static_cast<std::size_t>(e)];
  const Eigen::Vector3d a = mesh_->vertex(mesh_vertices_[edge.v[0]]);
  return a + (x / edge.length) * (mesh_->vertex(mesh_vertices_[edge.v[1]]) - a);
}

void WavefrontGeodesic::emit_point(const Eigen::Vector3d& p, double sigma, std::int32_t e, std::int32_t from,
                                   std::int32_t parent, std::span<const std::int32_t> not_into) {
  const Edge& edge = edges_[static_cast<std::size_t>(e)];
  const Eigen::Vector2d at = in_edge_frame(e, p);
  Window w{};
  w.sx = at.x();
  w.sy = -at.y();
  w.b0 = 0.0;
  w.b1 = edge.length;
  w.sigma = sigma;
  w.edge = e;
  w.from = from;
  w.parent = parent;
  for (std::int32_t i = 0; i < edge.num_faces; ++i) {
    w.face = edge_face_[static_cast<std::size_t>(edge.first_face + i)];
    if (std::find(not_into.begin(), not_into.end(), w.face) == not_into.end()) add_window(w);
  }
}

void WavefrontGeodesic::relax_vertex(std::int32_t v, double d, std::int32_t via) {
  double& current = vertex_d_[static_cast<std::size_t>(v)];
  if (!(d < current)) return;
  current = d;
  vertex_via_[static_cast<std::size_t>(v)] = via;
  if (emits_[static_cast<std::size_t>(v)] && d <= prune_) {
    heap_.push_back({d, -2 - v});
    std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
  }
}

namespace {

// The points of (l, r) where two windows' distances may cross: σ1 + |S1 − x|
// = σ2 + |S2 − x| on the edge, squared twice (so a root may be spurious; the
// caller compares the two between them). At most two.
int crossings(double s1, double a1, double h1, double s2, double a2, double h2, double l, double r, double scale,
              double out[2]) {
  const double delta = s2 - s1;
  const double alpha = 2.0 * (a2 - a1), beta = a1 * a1 - a2 * a2 + h1 * h1 - h2 * h2;
  double roots[2];
  int n = 0;
  if (std::abs(delta) <= 1e-13 * scale) {
    if (std::abs(alpha) > 1e-15 * scale) roots[n++] = -beta / alpha;
  } else {
    // |S1 − x| = M x + K, squared: a quadratic in x.
    const double k = (beta + delta * delta) / (2.0 * delta), m = alpha / (2.0 * delta);
    const double qa = 1.0 - m * m, qb = -2.0 * a1 - 2.0 * m * k, qc = a1 * a1 + h1 * h1 - k * k;
    if (std::abs(qa) <= 1e-12) {
      if (std::abs(qb) > 1e-15) roots[n++] = -qc / qb;
    } else {
      const double disc = qb * qb - 4.0 * qa * qc;
      if (disc >= 0.0) {
        const double root = std::sqrt(disc);
        const double q = -0.5 * (qb + (qb >= 0.0 ? root : -root));
        roots[n++] = q / qa;
        if (q != 0.0) roots[n++] = qc / q;
      }
    }
  }
  int kept = 0;
  for (int i = 0; i < n; ++i)
    if (roots[i] > l && roots[i] < r) out[kept++] = roots[i];
  if (kept == 2 && out[0] > out[1]) std::swap(out[0], out[1]);
  return kept;
}

// Removes [u, v] from a list of disjoint intervals, in place (the list's
// storage is reused from call to call).
void subtract(std::vector<std::pair<double, double>>& pieces, double u, double v) {
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    auto [a, b] = pieces[k];
    if (v <= a || u >= b) continue;
    if (u > a && v < b) {  // splits it in two
      pieces[k].second = u;
      pieces.insert(pieces.begin() + static_cast<std::ptrdiff_t>(k) + 1, {v, b});
      return;
    }
    if (u > a) {
      pieces[k].second = u;
    } else if (v < b) {
      pieces[k].first = v;
    } else {
      pieces.erase(pieces.begin() + static_cast<std::ptrdiff_t>(k));
      --k;
    }
  }
}

}  // namespace

std::size_t WavefrontGeodesic::side(std::int32_t e, std::int32_t f) const {
  const Edge& edge = edges_[static_cast<std::size_t>(e)];
  std::int32_t j = 0;
  while (j + 1 < edge.num_faces && edge_face_[static_cast<std::size_t>(edge.first_face + j)] != f) ++j;
  return static_cast<std::size_t>(edge.first_face + j);
}

void WavefrontGeodesic::add_window(Window w) {
  const Edge& edge = edges_[static_cast<std::size_t>(w.edge)];
  const double length = edge.length;
  w.b0 = std::max(0.0, w.b0);
  w.b1 = std::min(length, w.b1);
  if (!(w.b1 - w.b0 > 1e-12 * length) || !(w.sy < 0.0)) return;
  auto reach = [](const Window& x, double at) { return x.sigma + distance2d(at - x.sx, x.sy); };
  const double at_b0 = reach(w, w.b0), at_b1 = reach(w, w.b1);
  // An end of the edge that the window reaches is reached the way the
  // window's parent reaches the edge.
  if (w.b0 <= 1e-9 * length) relax_vertex(edge.v[0], reach(w, 0.0), w.parent);
  if (w.b1 >= length * (1.0 - 1e-9)) relax_vertex(edge.v[1], reach(w, length), w.parent);
  auto least = [&](const Window& x) {
    return x.sx > x.b0 && x.sx < x.b1 ? x.sigma - x.sy : std::min(reach(x, x.b0), reach(x, x.b1));
  };
  w.min_d = least(w);
  // Dropped when a vertex of the edge reaches even the window's far end
  // sooner (then, by the triangle inequality along the edge, every point
  // of it and everything beyond), or when it lies beyond the stop radius.
  const double slack = 1e-12 * (w.sigma + length);
  if (w.min_d > prune_ || vertex_d_[edge.v[1]] + (length - w.b0) < at_b0 - slack ||
      vertex_d_[edge.v[0]] + w.b1 < at_b1 - slack) {
    ++stats_.filtered;
    return;
  }
  // Against the windows already on this side of the edge: each point keeps
  // the one that reaches it first (the older one on a tie), so the windows
  // of a side never overlap.
  std::vector<std::pair<double, double>>& mine = scratch_pieces_;
  mine.assign(1, {w.b0, w.b1});
  std::vector<Trim>& trimmed = scratch_trims_;
  trimmed.clear();
  const double tiny = 1e-12 * length;
  const std::size_t here = side(w.edge, w.face);
  std::int32_t* link = &side_head_[here];
  for (std::int32_t i = *link; i >= 0 && !mine.empty(); i = *link) {
    Window& o = windows_[static_cast<std::size_t>(i)];
    if (!(o.b1 > o.b0)) {  // cut to nothing by a window before this one
      *link = o.next;
      continue;
    }
    link = &o.next;
    const double l = std::max(o.b0, w.b0), r = std::min(o.b1, w.b1);
    if (!(r - l > tiny)) continue;
    double cut[2];
    const int n = crossings(w.sigma, w.sx, w.sy, o.sigma, o.sx, o.sy, l, r, w.sigma + length, cut);
    const double ends[4] = {l, n > 0 ? cut[0] : r, n > 1 ? cut[1] : r, r};
    // Where w wins, o gives way: o keeps its interval less the span from
    // the first to the last stretch w wins (between them o may win a
    // stretch of the overlap, which it then keeps as a second piece).
    Trim trim{i, 0, {}};
    double lost_from = 0.0, lost_to = -1.0, kept_from = 0.0, kept_to = -1.0;
    for (int k = 0; k < 3; ++k) {
      const double u = ends[k], v = ends[k + 1];
      if (!(v - u > tiny)) continue;
      const double mid = 0.5 * (u + v);
      if (reach(w, mid) < reach(o, mid)) {
        if (lost_to < lost_from) lost_from = u;
        lost_to = v;
      } else {
        subtract(mine, u, v);
        if (lost_to >= lost_from) kept_from = u, kept_to = v;  // after a stretch w won
      }
    }
    if (lost_to < lost_from) continue;
    if (kept_to > lost_to) kept_from = 0.0, kept_to = -1.0;  // o's win came after the last loss: not between
    auto piece = [&](double a, double b) {
      if (b - a > tiny) trim.pieces[trim.count++] = {a, b};
    };
    piece(o.b0, lost_from);
    if (kept_to > kept_from) piece(kept_from, kept_to);
    piece(lost_to, o.b1);
    trimmed.push_back(trim);
  }
  auto keep = [&](Window x, bool queue) {
    x.next = side_head_[here];
    side_head_[here] = static_cast<std::int32_t>(windows_.size());
    if (queue) {
      heap_.push_back({x.min_d, static_cast<std::int32_t>(windows_.size())});
      std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
    }
    windows_.push_back(x);
    ++stats_.windows;
  };
  for (const Trim& trim : trimmed) {
    Window& o = windows_[static_cast<std::size_t>(trim.window)];
    if (trim.count == 0) {
      o.b0 = 0.0, o.b1 = -1.0;  // nothing left of it
      continue;
    }
    o.b0 = trim.pieces[0].first, o.b1 = trim.pieces[0].second;
    const Window copy = o;
    for (int k = 1; k < trim.count; ++k) {
      Window x = copy;
      x.b0 = trim.pieces[k].first, x.b1 = trim.pieces[k].second;
      x.min_d = least(x);
      keep(x, !copy.done);
    }
  }
  for (const auto& [a, b] : mine) {
    if (!(b - a > tiny)) continue;
    Window x = w;
    x.b0 = a, x.b1 = b;
    x.min_d = least(x);
    keep(x, true);
  }
}

void WavefrontGeodesic::propagate(std::int32_t id) {
  const Window w = windows_[static_cast<std::size_t>(id)];
  const Edge& edge = edges_[static_cast<std::size_t>(w.edge)];
  const double length = edge.length;
  double cx, cy;
  std::int32_t c;
  third_vertex(w.edge, w.face, cx, cy, c);
  if (!(cy > 0.0)) return;
  const double sx = w.sx, sy = w.sy;
  // Where the line from the source through the third vertex meets the edge.
  const double xc = sx + (cx - sx) * (-sy) / (cy - sy);
  if (xc >= w.b0 && xc <= w.b1) relax_vertex(c, w.sigma + distance2d(cx - sx, cy - sy), id);
  const Face& face = faces_[static_cast<std::size_t>(w.face)];
  // The 2D position of a vertex of the face in this window's frame.
  auto at = [&](std::int32_t v, double& x, double& y) {
    if (v == edge.v[0]) {
      x = 0.0, y = 0.0;
    } else if (v == edge.v[1]) {
      x = length, y = 0.0;
    } else {
      x = cx, y = cy;
    }
  };
  // The ray from the source through (x, 0), meeting the line p → q: the
  // parameter along it (0 at p, 1 at q).
  auto meet = [&](double x, double px, double py, double qx, double qy) {
    const double dx = x - sx, dy = -sy;
    const double den = cross(qx - px, qy - py, dx, dy);
    return den == 0.0 ? 0.5 : cross(sx - px, sy - py, dx, dy) / den;
  };
  for (int k = 0; k < 3; ++k) {
    const std::int32_t e = face.e[k];
    if (e == w.edge) continue;
    const Edge& child = edges_[static_cast<std::size_t>(e)];
    // This edge is a → c (left of the split) or c → b (right of it).
    const bool left = child.v[0] == edge.v[0] || child.v[1] == edge.v[0];
    const double lo = left ? w.b0 : std::max(w.b0, xc), hi = left ? std::min(w.b1, xc) : w.b1;
    if (!(hi > lo)) continue;
    double p0x, p0y, p1x, p1y;
    at(child.v[0], p0x, p0y);
    at(child.v[1], p1x, p1y);
    double t_lo = std::clamp(meet(lo, p0x, p0y, p1x, p1y), 0.0, 1.0);
    double t_hi = std::clamp(meet(hi, p0x, p0y, p1x, p1y), 0.0, 1.0);
    // The split at the third vertex lands exactly on it.
    const double t_c = child.v[0] == c ? 0.0 : 1.0;
    if (left ? hi == xc : lo == xc) (left ? t_hi : t_lo) = t_c;
    const double ux = (p1x - p0x) / child.length, uy = (p1y - p0y) / child.length;
    // The face's vertex off this edge has y < 0 in the child frame.
    double ox, oy;
    at(left ? edge.v[1] : edge.v[0], ox, oy);
    double nx = -uy, ny = ux;
    if ((ox - p0x) * nx + (oy - p0y) * ny > 0.0) nx = -nx, ny = -ny;
    Window out{};
    out.sx = (sx - p0x) * ux + (sy - p0y) * uy;
    out.sy = (sx - p0x) * nx + (sy - p0y) * ny;
    out.b0 = std::min(t_lo, t_hi) * child.length;
    out.b1 = std::max(t_lo, t_hi) * child.length;
    out.sigma = w.sigma;
    out.edge = e;
    out.parent = id;
    out.from = w.face;
    for (std::int32_t j = 0; j < child.num_faces; ++j) {
      const std::int32_t next = edge_face_[static_cast<std::size_t>(child.first_face + j)];
      if (next == w.face) continue;
      out.face = next;
      add_window(out);
    }
  }
}

void WavefrontGeodesic::emit_from_vertex(std::int32_t v) {
  ++stats_.vertex_sources;
  const double sigma = vertex_d_[static_cast<std::size_t>(v)];
  const Eigen::Vector3d p = mesh_->vertex(mesh_vertices_[v]);
  for (std::int32_t j = vertex_face_offsets_[v]; j < vertex_face_offsets_[v + 1]; ++j) {
    const std::int32_t g = vertex_faces_[static_cast<std::size_t>(j)];
    const Face& face = faces_[static_cast<std::size_t>(g)];
    for (int k = 0; k < 3; ++k) {
      const std::int32_t u = face.v[k];
      if (u != v) relax_vertex(u, sigma + (mesh_->vertex(mesh_vertices_[u]) - p).norm(), -2 - v);
    }
    for (int k = 0; k < 3; ++k) {
      const Edge& edge = edges_[static_cast<std::size_t>(face.e[k])];
      if (edge.v[0] != v && edge.v[1] != v) emit_point(p, sigma, face.e[k], g, -2 - v, {&g, 1});
    }
  }
}

void WavefrontGeodesic::set_source(const SurfacePoint& source, double stop_radius_m,
                                   std::span<const SurfacePoint> targets) {
  std::int32_t f = local_face(source.face);
  if (f < 0) {
    throw Error(ErrorKind::kInternal, "WavefrontGeodesic: the source face " + std::to_string(source.face) +
                                          " is not in the patch");
  }
  // Until the targets are settled, nothing is too far.
  prune_ = targets.empty() ? stop_radius_m : kInf;
  settled_ = kInf;
  vertex_d_.assign(mesh_vertices_.size(), kInf);
  vertex_via_.assign(mesh_vertices_.size(), -1);
  windows_.clear();
  heap_.clear();
  side_head_.assign(edge_face_.size(), -1);
  source_faces_.clear();
  source_vertex_ = -1;
  stats_ = {};
  has_source_ = true;
  Eigen::Vector3d p = position(*mesh_, source);
  // Where the source sits: inside a face, on an edge (every face of it), or on a vertex.
  const Face& given = faces_[static_cast<std::size_t>(f)];
  int zeros = 0, nonzero = 0;
  for (int k = 0; k < 3; ++k) {
    if (source.barycentric[k] <= 1e-12) {
      ++zeros;
    } else {
      nonzero = k;
    }
  }
  std::int32_t source_edge = -1;
  if (zeros >= 2) {
    source_vertex_ = given.v[nonzero];
  } else if (given.twin < 0) {
    // Inside a zero-area face: on the nearest of its edges that a face of
    // the sweep shares (the face lies on a line, so on one of them).
    double nearest = kInf;
    const Eigen::Vector3d given_point = p;
    for (int k = 0; k < 3; ++k) {
      const Edge& edge = edges_[static_cast<std::size_t>(given.e[k])];
      if (edge.num_faces == 0) continue;
      const Eigen::Vector3d on = on_edge(given.e[k], std::clamp(in_edge_frame(given.e[k], given_point).x(), 0.0, edge.length));
      if ((on - given_point).norm() < nearest) nearest = (on - given_point).norm(), source_edge = given.e[k], p = on;
    }
    if (source_edge < 0) {
      // A sliver no face of the sweep touches along an edge: it reaches its corners only.
      for (int k = 0; k < 3; ++k) {
        vertex_d_[static_cast<std::size_t>(given.v[k])] = (mesh_->vertex(mesh_vertices_[given.v[k]]) - p).norm();
      }
      source_point_ = p;
      for (int k = 0; k < 3; ++k) emit_from_vertex(given.v[k]);
    }
  } else if (zeros == 1) {
    for (int k = 0; k < 3; ++k)
      if (source.barycentric[k] <= 1e-12) source_edge = given.e[(k + 1) % 3];
  } else {
    f = given.twin;
  }
  source_point_ = p;
  if (source_vertex_ >= 0) {
    for (std::int32_t j = vertex_face_offsets_[source_vertex_]; j < vertex_face_offsets_[source_vertex_ + 1]; ++j)
      source_faces_.push_back(vertex_faces_[static_cast<std::size_t>(j)]);
    vertex_d_[static_cast<std::size_t>(source_vertex_)] = 0.0;
    emit_from_vertex(source_vertex_);
  } else if (source_edge >= 0 || given.twin >= 0) {
    if (source_edge >= 0) {
      const Edge& edge = edges_[static_cast<std::size_t>(source_edge)];
      for (std::int32_t j = 0; j < edge.num_faces; ++j) source_faces_.push_back(edge_face_[static_cast<std::size_t>(edge.first_face + j)]);
    } else {
      source_faces_.push_back(f);
    }
    for (const std::int32_t g : source_faces_) {
      const Face& face = faces_[static_cast<std::size_t>(g)];
      for (int k = 0; k < 3; ++k) relax_vertex(face.v[k], (mesh_->vertex(mesh_vertices_[face.v[k]]) - p).norm(), -1);
      for (int k = 0; k < 3; ++k) {
        if (face.e[k] != source_edge) emit_point(p, 0.0, face.e[k], g, -1, source_faces_);
      }
    }
  }
  std::sort(source_faces_.begin(), source_faces_.end());
  // Whether every target is nearer than `key` (then final: what is swept
  // later is farther); the farthest of them bounds what is worth sweeping.
  std::vector<std::int32_t> target_faces(targets.size());
  std::vector<Eigen::Vector3d> target_points(targets.size());
  for (std::size_t t = 0; t < targets.size(); ++t) {
    target_faces[t] = swept_face(targets[t].face);
    target_points[t] = position(*mesh_, targets[t]);
  }
  std::vector<std::size_t> open(targets.size());  // the targets not settled yet
  std::iota(open.begin(), open.end(), std::size_t{0});
  std::erase_if(open, [&](std::size_t t) { return target_faces[t] < 0; });
  double settled_farthest = 0.0;
  auto targets_settled = [&](double key) {
    double farthest = settled_farthest;
    std::erase_if(open, [&](std::size_t t) {
      const double d = distance_in_face(target_faces[t], target_points[t]);
      farthest = std::max(farthest, d);
      if (d > key) return false;
      settled_farthest = std::max(settled_farthest, d);
      return true;
    });
    prune_ = std::max(stop_radius_m, farthest);
    return open.empty();
  };
  std::int64_t pops = 0;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
    const Event event = heap_.back();
    heap_.pop_back();
    if (event.key > stop_radius_m && (targets.empty() || (++pops % 16 == 0 && targets_settled(event.key)))) {
      settled_ = event.key;
      break;
    }
    if (event.id >= 0) {
      Window& live = windows_[static_cast<std::size_t>(event.id)];
      if (live.done || !(live.b1 > live.b0)) continue;
      live.done = true;
      propagate(event.id);
    } else {
      const std::int32_t v = -2 - event.id;
      if (event.key == vertex_d_[static_cast<std::size_t>(v)]) emit_from_vertex(v);
    }
  }
  settled_ = std::min(settled_, prune_);
  stats_.bytes = windows_.capacity() * sizeof(Window) + heap_.capacity() * sizeof(Event) +
                 vertex_d_.capacity() * sizeof(double) + side_head_.capacity() * sizeof(std::int32_t);
}

double WavefrontGeodesic::distance_on_edge(std::int32_t e, double x, Via* via) const {
  const Edge& edge = edges_[static_cast<std::size_t>(e)];
  double best = kInf;
  auto offer = [&](double d, std::int32_t kind) {
    if (!(d < best)) return;
    best = d;
    if (via) *via = {kind, on_edge(e, x)};
  };
  offer(vertex_d_[static_cast<std::size_t>(edge.v[0])] + x, -2 - edge.v[0]);
  offer(vertex_d_[static_cast<std::size_t>(edge.v[1])] + (edge.length - x), -2 - edge.v[1]);
  for (std::int32_t j = 0; j < edge.num_faces; ++j) {
    for (std::int32_t i = side_head_[static_cast<std::size_t>(edge.first_face + j)]; i >= 0;
         i = windows_[static_cast<std::size_t>(i)].next) {
      const Window& w = windows_[static_cast<std::size_t>(i)];
      if (x >= w.b0 && x <= w.b1) offer(w.sigma + distance2d(x - w.sx, w.sy), i);
    }
  }
  return best;
}

double WavefrontGeodesic::distance_in_face(std::int32_t f, const Eigen::Vector3d& q, Via* via) const {
  const Face& face = faces_[static_cast<std::size_t>(f)];
  double best = kInf;
  auto offer = [&](double d, std::int32_t kind, const Eigen::Vector3d& at) {
    if (!(d < best)) return;
    best = d;
    if (via) *via = {kind, at};
  };
  for (int k = 0; k < 3; ++k) {
    offer(vertex_d_[static_cast<std::size_t>(face.v[k])] + (mesh_->vertex(mesh_vertices_[face.v[k]]) - q).norm(),
          -2 - face.v[k], q);
  }
  if (face.twin < 0) {
    // A zero-area face: its points lie on its edges, answered there.
    for (int k = 0; k < 3; ++k) {
      const double x = std::clamp(in_edge_frame(face.e[k], q).x(), 0.0, edges_[static_cast<std::size_t>(face.e[k])].length);
      Via there;
      const double d = distance_on_edge(face.e[k], x, via ? &there : nullptr);
      offer(d + (on_edge(face.e[k], x) - q).norm(), there.kind, there.at);
    }
    return best;
  }
  if (std::binary_search(source_faces_.begin(), source_faces_.end(), f)) offer((source_point_ - q).norm(), -1, q);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d at = in_edge_frame(face.e[k], q);
    const double x = at.x(), y = at.y();
    const double slack = 1e-12 * edges_[static_cast<std::size_t>(face.e[k])].length;
    for (std::int32_t i = side_head_[side(face.e[k], f)]; i >= 0; i = windows_[static_cast<std::size_t>(i)].next) {
      const Window& w = windows_[static_cast<std::size_t>(i)];
      // Seen through the window: the line from the source to q crosses its interval.
      const double crossing = w.sx + (x - w.sx) * (-w.sy) / (y - w.sy);
      if (crossing >= w.b0 - slack && crossing <= w.b1 + slack) offer(w.sigma + distance2d(x - w.sx, y - w.sy), i, q);
    }
  }
  return best;
}

std::optional<GeodesicPath> WavefrontGeodesic::path(const SurfacePoint& target) const {
  if (!has_source_) throw Error(ErrorKind::kInternal, "WavefrontGeodesic::path before set_source");
  const std::int32_t f = swept_face(target.face);
  if (f < 0) return std::nullopt;
  const Eigen::Vector3d q = position(*mesh_, target);
  Via via;
  if (!answered(distance_in_face(f, q, &via))) return std::nullopt;
  // Back from the target to the source: through each window's edge where
  // the straight line to its source crosses it, and through re-emitting vertices.
  GeodesicPath out;
  auto add = [&](const Eigen::Vector3d& p, std::int32_t local) {
    if (!out.points.empty() && (out.points.back() - p).norm() <= 1e-15 * (1.0 + p.norm())) return;
    out.points.push_back(p);
    out.faces.push_back(mesh_faces_[static_cast<std::size_t>(local)]);
  };
  add(q, f);
  if ((via.at - q).norm() > 0.0) add(via.at, f);
  std::int32_t kind = via.kind;
  Eigen::Vector3d at = via.at;
  std::int32_t at_face = f;
  const std::size_t bound = windows_.size() + mesh_vertices_.size() + 2;
  for (std::size_t steps = 0; kind != -1; ++steps) {
    if (steps > bound) throw Error(ErrorKind::kInternal, "WavefrontGeodesic::path: the way back does not end");
    if (kind <= -2) {
      const std::int32_t v = -2 - kind;
      at = mesh_->vertex(mesh_vertices_[v]);
      if (vertex_face_offsets_[v + 1] > vertex_face_offsets_[v]) at_face = vertex_faces_[static_cast<std::size_t>(vertex_face_offsets_[v])];
      add(at, at_face);
      kind = vertex_via_[static_cast<std::size_t>(v)];
      continue;
    }
    const Window& w = windows_[static_cast<std::size_t>(kind)];
    const Edge& edge = edges_[static_cast<std::size_t>(w.edge)];
    const Eigen::Vector2d p = in_edge_frame(w.edge, at);
    const double x = p.y() <= 1e-15 * edge.length ? p.x() : w.sx + (p.x() - w.sx) * (-w.sy) / (p.y() - w.sy);
    at = on_edge(w.edge, std::clamp(x, 0.0, edge.length));
    at_face = w.from;
    add(at, at_face);
    kind = w.parent;
  }
  add(source_point_, source_faces_.empty() ? at_face : source_faces_.front());
  std::reverse(out.points.begin(), out.points.end());
  std::reverse(out.faces.begin(), out.faces.end());
  for (std::size_t k = 1; k < out.points.size(); ++k) out.length += (out.points[k] - out.points[k - 1]).norm();
  return out;
}

std::optional<double> WavefrontGeodesic::distance(const SurfacePoint& target) const {
  if (!has_source_) throw Error(ErrorKind::kInternal, "WavefrontGeodesic::distance before set_source");
  const std::int32_t f = swept_face(target.face);
  if (f < 0) return std::nullopt;
  const double d = distance_in_face(f, position(*mesh_, target));
  if (!answered(d)) return std::nullopt;
  return d;
}

std::vector<double> WavefrontGeodesic::distances_to_centroids(std::span<const std::int32_t> faces) const {
  std::vector<double> out(faces.size(), -1.0);
  for (std::size_t k = 0; k < faces.size(); ++k) {
    if (const std::optional<double> d = distance({faces[k], Eigen::Vector3d::Constant(1.0 / 3.0)})) out[k] = *d;
  }
  return out;
}

double WavefrontGeodesic::vertex_distance(std::int32_t mesh_vertex) const {
  const std::int32_t v = local_vertex(mesh_vertex);
  if (v < 0 || !has_source_) return -1.0;
  const double d = vertex_d_[static_cast<std::size_t>(v)];
  return answered(d) ? d : -1.0;
}

}  // namespace coverpath
