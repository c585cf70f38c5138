// FCL lives in this file only; its headers are heavy and template-laden.
#include "coverpath/robot/collision.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/view/ray_caster.h"
#include "detail/capsule_mesh.h"
#include "detail/segment_distance.h"

#include <fcl/fcl.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <set>
#include <vector>

namespace coverpath {
namespace {

using Geometry = std::shared_ptr<fcl::CollisionGeometryd>;

// A pose that puts a z-aligned shape's centre at the segment's middle and its
// axis along the segment.
fcl::Transform3d along(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  const Eigen::Vector3d d = b - a;
  if (d.norm() > 1e-12) t.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d).toRotationMatrix();
  t.translation() = 0.5 * (a + b);
  return t;
}

// One moving body of the arm: a capsule in a DH frame, or the nozzle on the flange.
struct Body {
  std::string name;
  int frame = 0;
  Eigen::Vector3d a, b;  // the axis segment in that frame
  Geometry geometry;
  double radius = 0.0;  // margin included
  int chain = 0;  // position along the arm; bodies less than 3 apart are neighbours
  bool fixed = false;  // the base: mounted on the table, never tested against it
  bool axial = false;  // on the flange axis (frames 5 and 6, x = y = 0): its pose follows the flange alone
  bool cylinder = false;  // a flat-ended cylinder (the nozzle), not a capsule
  // A box or mesh inside the capsule (ExactShape): tested where the capsule touches.
  Geometry exact;
  Eigen::Isometry3d exact_pose = Eigen::Isometry3d::Identity();  // in the frame
};

// A BVH over a mesh's triangles, in the mesh's frame.
std::shared_ptr<fcl::BVHModel<fcl::RSSd>> mesh_bvh(const TriMesh& mesh, const std::string& name) {
  auto model = std::make_shared<fcl::BVHModel<fcl::RSSd>>();
  model->beginModel(mesh.num_faces(), mesh.num_vertices());
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    model->addTriangle(mesh.vertex(mesh.faces()(f, 0)), mesh.vertex(mesh.faces()(f, 1)), mesh.vertex(mesh.faces()(f, 2)));
  }
  if (model->endModel() != fcl::BVH_OK) throw Error(ErrorKind::kInternal, "FCL could not build the BVH of " + name);
  return model;
}

}  // namespace

struct PartModel::Impl {
  TriMesh mesh;
  std::optional<detail::CapsuleMesh> surface;  // for the exact capsule, cylinder and box tests
  std::optional<RayCaster> rays;               // for the inside test
  bool closed = false;
  Eigen::AlignedBox3d box;
  // FCL's, only for obstacles given as meshes (built the first time one is tested).
  mutable std::once_flag bvh_once;
  mutable std::shared_ptr<fcl::BVHModel<fcl::RSSd>> bvh;
  const std::shared_ptr<fcl::BVHModel<fcl::RSSd>>& fcl_bvh() const {
    std::call_once(bvh_once, [&] { bvh = mesh_bvh(mesh, "the part"); });
    return bvh;
  }
};

PartModel::PartModel(const TriMesh& part, bool closed) : impl_(std::make_unique<Impl>()) {
  impl_->mesh = part;
  impl_->surface.emplace(part);
  impl_->rays.emplace(part);
  impl_->closed = closed;
  impl_->box = part.bounding_box();
}

PartModel::~PartModel() = default;

struct CollisionChecker::Impl {
  ArmModel robot;
  double step = 0.0;
  std::vector<Body> bodies;
  std::set<std::pair<std::size_t, std::size_t>> allowed;  // body pairs (i < j) never checked (Cell::allowed_contacts)
  std::vector<std::pair<std::string, fcl::CollisionObjectd>> world;  // the obstacles
  std::vector<Obstacle> obstacles;                                   // as the cell gives them, in world's order
  Eigen::Isometry3d part_pose = Eigen::Isometry3d::Identity();
  std::shared_ptr<const PartModel> model;
  const PartModel::Impl* part = nullptr;
  // Robot base frame → the part's frame; `identity` when the model was built
  // in the base frame (then nothing is transformed, to the last bit).
  Eigen::Isometry3d to_part = Eigen::Isometry3d::Identity();
  bool identity = true;
  fcl::CollisionRequestd request;
  double margin = 0.0;  // the cell's collision margin: exact shapes are tested with it by FCL's distance

  // Two shapes, one of them exact, within the margin of each other.
  bool exact_touch(const fcl::CollisionObjectd& x, const fcl::CollisionObjectd& y) const {
    fcl::CollisionResultd result;
    fcl::collide(&x, &y, request, result);
    if (result.isCollision()) return true;
    if (margin <= 0.0) return false;
    fcl::DistanceRequestd ask;
    ask.gjk_solver_type = fcl::GST_INDEP;
    fcl::DistanceResultd found;
    fcl::distance(&x, &y, ask, found);
    return found.min_distance < margin;
  }
  // Per obstacle (in `world`'s order): base frame → its own frame, and its box there.
  std::vector<Eigen::Isometry3d> obstacle_from_base;
  std::vector<Eigen::AlignedBox3d> obstacle_box;

  Eigen::Vector3d in_part(const Eigen::Vector3d& p) const { return identity ? p : Eigen::Vector3d(to_part * p); }

  bool point_inside_part(const Eigen::Vector3d& p) const {
    // Parity of crossings along a direction no axis-aligned face is parallel to.
    const Eigen::Vector3d d = Eigen::Vector3d(0.5773, 0.5774, 0.5776).normalized();
    return part->rays->crossings(in_part(p), identity ? d : Eigen::Vector3d(to_part.linear() * d)) % 2 == 1;
  }

  // The part against `body`, whose axis runs a → b in the base frame (its
  // exact shape, if it has one, at `exact_in_base`).
  bool hits_part(const Body& body, const Eigen::Vector3d& base_a, const Eigen::Vector3d& base_b,
                 const Eigen::Isometry3d& exact_in_base = Eigen::Isometry3d::Identity()) const {
    const double radius = body.radius;
    const Eigen::Vector3d a = in_part(base_a), b = in_part(base_b);
    // Far from the part's box: free. Cheap, and true for most links.
    const Eigen::AlignedBox3d swept(a.cwiseMin(b).array() - radius, a.cwiseMax(b).array() + radius);
    if (!swept.intersects(part->box)) return false;
    // A capsule is its axis grown by its radius: the segment–triangle distance decides, exactly.
    const detail::CapsuleMesh& surface = *part->surface;
    if (body.exact) {
      // The capsule envelopes the shape: free where it is free, else FCL decides.
      if (!surface.touches(a, b, radius)) return false;
      const Eigen::Isometry3d in_part_frame = identity ? exact_in_base : to_part * exact_in_base;
      const fcl::CollisionObjectd shape(body.exact, fcl::Transform3d(in_part_frame.matrix()));
      const fcl::CollisionObjectd mesh(part->fcl_bvh(), fcl::Transform3d::Identity());
      return exact_touch(shape, mesh);
    }
    if (!body.cylinder) return surface.touches(a, b, radius);
    // A cylinder lies between two capsules on its axis: the one of the same
    // length (free there: free) and the one shortened by the radius at each
    // end (touching there: touching). The exact test decides between the two.
    if (!surface.touches(a, b, radius)) return false;
    const Eigen::Vector3d d = b - a;
    const double length = d.norm();
    if (length > 2.0 * radius && surface.touches(a + d * (radius / length), b - d * (radius / length), radius)) return true;
    return surface.touches_cylinder(a, b, radius);
  }

  // The first obstacle that `body`,
  // whose axis runs a → b in the base frame, touches. FCL decides only where
  // the body's box, grown by its radius, meets the obstacle's own box (in
  // the obstacle's frame): most links are far from the table and the holder.
  const std::string* hit_obstacle(const Body& body, const fcl::Transform3d& pose, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b) const {
    std::optional<fcl::CollisionObjectd> object;
    for (std::size_t o = 0; o < world.size(); ++o) {
      const Eigen::Vector3d la = obstacle_from_base[o] * a, lb = obstacle_from_base[o] * b;
      const Eigen::AlignedBox3d swept(la.cwiseMin(lb).array() - body.radius, la.cwiseMax(lb).array() + body.radius);
      if (!swept.intersects(obstacle_box[o])) continue;
      if (!object) object.emplace(body.exact ? body.exact : body.geometry, pose);
      if (body.exact) {
        if (exact_touch(*object, world[o].second)) return &world[o].first;
        continue;
      }
      fcl::CollisionResultd result;
      fcl::collide(&*object, &world[o].second, request, result);
      if (result.isCollision()) return &world[o].first;
    }
    return nullptr;
  }

  // Axial bodies against the obstacles and the part, from the flange pose.
  bool tool_collides(const Eigen::Isometry3d& flange) const {
    for (const Body& body : bodies) {
      if (!body.axial) continue;
      const Eigen::Vector3d shift(0.0, 0.0, body.frame == 5 ? -robot.d6 : 0.0);
      const Eigen::Vector3d a = flange * (body.a + shift), b = flange * (body.b + shift);
      const fcl::Transform3d pose = flange * along(body.a + shift, body.b + shift);
      if (hit_obstacle(body, pose, a, b) != nullptr || hits_part(body, a, b)) return true;
    }
    return false;
  }

  // The first collision at q, or {} when free. Cheap tests first: self, the
  // obstacles, then the part.
  std::optional<std::string> first_collision(const Joints& q) const {
    const auto frames = joint_frames(robot, q);
    std::vector<fcl::Transform3d> poses;
    std::vector<Eigen::Vector3d> ends(2 * bodies.size());  // each body's axis, base frame
    poses.reserve(bodies.size());
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      const Body& body = bodies[i];
      poses.push_back(body.exact ? fcl::Transform3d((frames[body.frame] * body.exact_pose).matrix())
                                 : frames[body.frame] * along(body.a, body.b));
      ends[2 * i] = frames[body.frame] * body.a;
      ends[2 * i + 1] = frames[body.frame] * body.b;
    }
    // Self-collision: capsule against capsule is a segment distance (the
    // nozzle counts as a capsule here, a little larger at its ends).
    for (std::size_t i = 0; i < bodies.size(); ++i)
      for (std::size_t j = i + 1; j < bodies.size(); ++j) {
        if (std::abs(bodies[j].chain - bodies[i].chain) < 3 || allowed.contains({i, j})) continue;
        const double reach = bodies[i].radius + bodies[j].radius;
        if (detail::segment_distance_squared(ends[2 * i], ends[2 * i + 1], ends[2 * j], ends[2 * j + 1]) >= reach * reach) {
          continue;
        }
        if (bodies[i].exact || bodies[j].exact) {
          // The capsules meet: the shapes themselves decide.
          // Capsules carry the margin in their radius; an exact shape gets it from the distance.
          const fcl::CollisionObjectd x(bodies[i].exact ? bodies[i].exact : bodies[i].geometry, poses[i]);
          const fcl::CollisionObjectd y(bodies[j].exact ? bodies[j].exact : bodies[j].geometry, poses[j]);
          if (!exact_touch(x, y)) continue;
        }
        return bodies[i].name + " / " + bodies[j].name;
      }
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      if (bodies[i].fixed) continue;
      if (const std::string* obstacle = hit_obstacle(bodies[i], poses[i], ends[2 * i], ends[2 * i + 1])) {
        return bodies[i].name + " / " + *obstacle;
      }
    }
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      if (bodies[i].fixed) continue;
      if (hits_part(bodies[i], ends[2 * i], ends[2 * i + 1], Eigen::Isometry3d(poses[i].matrix()))) {
        return bodies[i].name + " / part";
      }
    }
    if (part->closed) {
      for (std::size_t i = 0; i < bodies.size(); ++i) {
        if (!bodies[i].fixed && point_inside_part(0.5 * (ends[2 * i] + ends[2 * i + 1]))) {
          return bodies[i].name + " / inside part";
        }
      }
    }
    return std::nullopt;
  }
};

CollisionChecker::CollisionChecker(const Cell& cell, const TriMesh& part, const RobotOptions& options)
    : CollisionChecker(cell, std::make_shared<const PartModel>(part, options.part_closed), Eigen::Isometry3d::Identity(),
                       options) {}

CollisionChecker::CollisionChecker(const Cell& cell, std::shared_ptr<const PartModel> model,
                                   const Eigen::Isometry3d& part_pose, const RobotOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.robot = cell.robot;
  s.step = options.check_step_rad;
  s.request.gjk_solver_type = fcl::GST_INDEP;  // libccd's GJK has known hangs
  const double margin = cell.collision_margin_m;
  s.margin = margin;
  // Position along the arm: bodies less than 3 apart are neighbours, never
  // checked against each other. A UR's capsules count one by one; a URDF
  // arm's by their link, two apart per link, so that a link's own bodies and
  // its neighbours' are left out and those two links apart are checked.
  int chain = 0;
  const int flange = cell.robot.dof();
  for (const LinkCapsule& c : cell.links) {
    const int at = c.link >= 0 ? 2 * c.link : chain++;
    s.bodies.push_back({c.name, c.frame, c.a, c.b,
                        std::make_shared<fcl::Capsuled>(c.radius + margin, std::max(1e-9, (c.b - c.a).norm())),
                        c.radius + margin, at, c.link >= 0 ? c.link == 0 : c.name == "base",
                        // A UR's frame 5 has the flange axis as its z; a URDF arm's only the
                        // flange's. A box or mesh is no solid of revolution about it.
                        !c.exact && (c.frame == flange || (c.frame == 5 && cell.robot.chain == nullptr)) &&
                            c.a.head<2>().isZero() && c.b.head<2>().isZero()});
    if (c.exact) {
      Body& body = s.bodies.back();
      body.exact_pose = c.exact->pose;
      if (c.exact->kind == ExactShape::Kind::kBox) {
        body.exact = std::make_shared<fcl::Boxd>(c.exact->size);
      } else {
        body.exact = mesh_bvh(*c.exact->mesh, "link body '" + c.name + "'");
      }
    }
  }
  for (const auto& [x, y] : cell.allowed_contacts) {
    for (std::size_t i = 0; i < s.bodies.size(); ++i) {
      for (std::size_t j = 0; j < s.bodies.size(); ++j) {
        if (i != j && s.bodies[i].name == x && s.bodies[j].name == y) s.allowed.insert({std::min(i, j), std::max(i, j)});
      }
    }
  }
  if (!cell.links.empty() && cell.links.front().link >= 0) chain = 2 * flange;  // the nozzle is on the last link, n
  s.bodies.push_back({"nozzle", flange, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, cell.tool.length_m),
                      std::make_shared<fcl::Cylinderd>(cell.tool.radius_m + margin, cell.tool.length_m),
                      cell.tool.radius_m + margin, chain++, false, true, true});
  for (const Obstacle& o : cell.obstacles) {
    s.obstacles.push_back(o);
    Geometry g;
    if (o.shape == Obstacle::Shape::kBox) {
      g = std::make_shared<fcl::Boxd>(o.size);
    } else if (o.shape == Obstacle::Shape::kCylinder) {
      g = std::make_shared<fcl::Cylinderd>(o.radius, o.length);
    } else {
      g = mesh_bvh(o.mesh, "obstacle '" + o.name + "'");
    }
    s.world.emplace_back(o.name, fcl::CollisionObjectd(g, fcl::Transform3d(o.pose.matrix())));
    s.obstacle_from_base.push_back(o.pose.inverse());
    Eigen::AlignedBox3d box;
    if (o.shape == Obstacle::Shape::kBox) {
      box = Eigen::AlignedBox3d(-0.5 * o.size, 0.5 * o.size);
    } else if (o.shape == Obstacle::Shape::kCylinder) {
      const Eigen::Vector3d half(o.radius, o.radius, 0.5 * o.length);
      box = Eigen::AlignedBox3d(-half, half);
    } else {
      box = o.mesh.bounding_box();
    }
    s.obstacle_box.push_back(box);
  }
  s.model = std::move(model);
  s.part = &s.model->impl();
  s.identity = part_pose.matrix() == Eigen::Matrix4d::Identity();
  s.to_part = part_pose.inverse();
  s.part_pose = part_pose;
}

CollisionChecker::~CollisionChecker() = default;

std::int32_t CollisionChecker::bodies() const { return static_cast<std::int32_t>(impl_->bodies.size()); }

bool CollisionChecker::in_collision(const Joints& q) const {
  const auto start = std::chrono::steady_clock::now();
  const bool hit = impl_->first_collision(q).has_value();
  checks_.fetch_add(1, std::memory_order_relaxed);
  nanoseconds_.fetch_add(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start).count(),
      std::memory_order_relaxed);
  return hit;
}

bool CollisionChecker::tool_in_collision(const Eigen::Isometry3d& flange) const {
  return impl_->tool_collides(flange);
}

std::string CollisionChecker::part_contact() const {
  const auto& world = impl_->world;
  // The arm's base stands still (frame 0 is the base frame): the part must keep clear of it.
  for (const Body& body : impl_->bodies) {
    if (!body.fixed || body.frame != 0) continue;
    if (impl_->hits_part(body, body.a, body.b, body.exact_pose)) return "the arm's " + body.name;
  }
  const Impl& s = *impl_;
  for (std::size_t o = 0; o < world.size(); ++o) {
    const Obstacle& obstacle = s.obstacles[o];
    if (obstacle.name == "holder") continue;
    // The obstacle in the part's frame, where the part's tree is.
    const Eigen::Isometry3d in_part = s.to_part * obstacle.pose;
    bool hit = false;
    if (obstacle.shape == Obstacle::Shape::kBox) {
      hit = s.part->surface->touches_box(in_part, 0.5 * obstacle.size);
    } else if (obstacle.shape == Obstacle::Shape::kCylinder) {
      const Eigen::Vector3d half(0.0, 0.0, 0.5 * obstacle.length);
      hit = s.part->surface->touches_cylinder(in_part * -half, in_part * half, obstacle.radius);
    } else {
      const fcl::CollisionObjectd part(s.part->fcl_bvh(), fcl::Transform3d(s.part_pose.matrix()));
      fcl::CollisionResultd result;
      fcl::collide(&part, &world[o].second, impl_->request, result);
      hit = result.isCollision();
    }
    if (hit) return "obstacle '" + world[o].first + "'";
  }
  return "";
}

std::string CollisionChecker::explain(const Joints& q) const { return impl_->first_collision(q).value_or(""); }

bool CollisionChecker::motion_free(const Joints& a, const Joints& b) const { return motion_free(a, b, impl_->step); }

bool CollisionChecker::motion_free(const Joints& a, const Joints& b, double step_rad) const {
  const double span = (b - a).cwiseAbs().maxCoeff();
  const int steps = std::max(1, static_cast<int>(std::ceil(span / step_rad)));
  // Ends first, then by bisection order so a blocked motion fails early.
  if (in_collision(a) || in_collision(b)) return false;
  for (int stride = 1 << static_cast<int>(std::ceil(std::log2(steps))); stride >= 1; stride /= 2) {
    for (int k = stride; k < steps; k += 2 * stride) {
      if (in_collision(a + (b - a) * (static_cast<double>(k) / steps))) return false;
    }
  }
  return true;
}

}  // namespace coverpath
