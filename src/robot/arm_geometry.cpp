// A URDF arm's collision bodies as the checker's capsules: every
// `<collision>` shape enveloped by a capsule in the frame of joint_frames()
// that carries it (a box or mesh keeping its exact shape for the narrow test), and the pairs of bodies that touch in (almost) every
// configuration, which the self-collision test then leaves out (as MoveIt's
// setup assistant disables "always in collision" pairs).
#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/robot/cell.h"
#include "coverpath/robot/serial_chain.h"

#include "detail/segment_distance.h"

#include <Eigen/Eigenvalues>

#include <map>
#include <random>

namespace coverpath {
namespace {

// The capsule around points: along their principal axis, from the lowest
// to the highest projection, with the largest distance from that axis.
void envelope(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d& a, Eigen::Vector3d& b, double& radius) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  const Eigen::Vector3d axis = eigen.eigenvectors().col(2);
  double lo = 1e300, hi = -1e300;
  radius = 0.0;
  for (const Eigen::Vector3d& p : points) {
    const double t = (p - mean).dot(axis);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
    radius = std::max(radius, (p - mean - t * axis).norm());
  }
  a = mean + lo * axis;
  b = mean + hi * axis;
}

}  // namespace

std::vector<LinkCapsule> urdf_link_capsules(const SerialChain& chain) {
  std::vector<LinkCapsule> capsules;
  std::map<std::string, int> per_link;
  const Eigen::Isometry3d flange_from_last = chain.tip.inverse();
  const int last = chain.dof() - 1;
  for (const LinkShape& shape : chain.shapes) {
    LinkCapsule c;
    const int count = per_link[shape.link]++;
    c.name = count == 0 ? shape.link : shape.link + "#" + std::to_string(count + 1);
    // joint_frames(): 0 the base, 1..n−1 joints 1..n−1, n the flange (the
    // last link's shapes moved there).
    c.frame = shape.joint < 0 ? 0 : shape.joint + 1;
    c.link = shape.joint + 1;
    const Eigen::Isometry3d place = shape.joint == last ? flange_from_last * shape.origin : shape.origin;
    Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
    switch (shape.kind) {
      case LinkShape::Kind::kSphere:
        c.radius = shape.size.x();
        break;
      case LinkShape::Kind::kCylinder:
        // Along its z: the capsule's caps reach past its ends (conservative).
        a = Eigen::Vector3d(0, 0, -0.5 * shape.size.z());
        b = -a;
        c.radius = shape.size.x();
        break;
      case LinkShape::Kind::kBox: {
        // Along its longest edge, enveloping the cross-section's corners.
        int axis = 0;
        shape.size.maxCoeff(&axis);
        a[axis] = -0.5 * shape.size[axis];
        b[axis] = 0.5 * shape.size[axis];
        Eigen::Vector3d across = 0.5 * shape.size;
        across[axis] = 0.0;
        c.radius = across.norm();
        auto exact = std::make_shared<ExactShape>();
        exact->kind = ExactShape::Kind::kBox;
        exact->pose = place;
        exact->size = shape.size;
        c.exact = std::move(exact);
        break;
      }
      case LinkShape::Kind::kMesh: {
        ReadOptions read;
        read.units = Units::kMetres;  // URDF meshes are in metres (times their scale)
        LoadedMesh mesh;
        try {
          mesh = read_mesh(shape.mesh, read);
        } catch (const Error& e) {
          throw CellError(chain.source.string() + ": link '" + shape.link + "': its collision mesh: " + e.what());
        }
        std::vector<Eigen::Vector3d> points;
        Vertices scaled(mesh.mesh.num_vertices(), 3);
        for (std::int32_t v = 0; v < mesh.mesh.num_vertices(); ++v) {
          points.push_back(mesh.mesh.vertex(v).cwiseProduct(shape.scale));
          scaled.row(v) = points.back().transpose();
        }
        envelope(points, a, b, c.radius);
        auto exact = std::make_shared<ExactShape>();
        exact->kind = ExactShape::Kind::kMesh;
        exact->pose = place;
        exact->mesh = std::make_shared<const TriMesh>(std::move(scaled), Faces(mesh.mesh.faces()));
        c.exact = std::move(exact);
        break;
      }
    }
    c.a = place * a;
    c.b = place * b;
    capsules.push_back(std::move(c));
  }
  return capsules;
}

std::vector<std::pair<std::string, std::string>> always_touching(const ArmModel& arm,
                                                                 const std::vector<LinkCapsule>& capsules,
                                                                 int samples) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::size_t n = capsules.size();
  std::vector<int> touching(n * n, 0);
  for (int s = 0; s < samples; ++s) {
    Joints q(arm.dof());
    for (int i = 0; i < arm.dof(); ++i) q[i] = arm.lower[i] + unit(rng) * (arm.upper[i] - arm.lower[i]);
    const auto frames = joint_frames(arm, q);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const LinkCapsule& x = capsules[i];
        const LinkCapsule& y = capsules[j];
        if (std::abs(x.link - y.link) <= 1) continue;  // adjacent links are never checked
        const Eigen::Isometry3d& fx = frames[static_cast<std::size_t>(x.frame)];
        const Eigen::Isometry3d& fy = frames[static_cast<std::size_t>(y.frame)];
        const double reach = x.radius + y.radius;
        if (detail::segment_distance_squared(fx * x.a, fx * x.b, fy * y.a, fy * y.b) < reach * reach) {
          ++touching[i * n + j];
        }
      }
    }
  }
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if (touching[i * n + j] >= samples * 95 / 100) out.emplace_back(capsules[i].name, capsules[j].name);
    }
  }
  return out;
}

}  // namespace coverpath
