// A serial chain from a URDF, read with urdfdom: the moving joints from
// base_link to tip_link with fixed joints folded into their origins, the
// limits, and the collision shapes of the links the chain moves.
#include "coverpath/core/exceptions.h"
#include "coverpath/robot/serial_chain.h"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

namespace coverpath {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail(const fs::path& urdf, const std::string& problem) {
  throw CellError(urdf.string() + ": " + problem);
}

// urdfdom explains a rejection through console_bridge, on stderr by
// default: collected here for the error message instead. The handler is
// process-wide, hence the lock.
class CollectUrdfMessages : public console_bridge::OutputHandler {
 public:
  CollectUrdfMessages() : lock_(mutex()) { console_bridge::useOutputHandler(this); }
  ~CollectUrdfMessages() override { console_bridge::restorePreviousOutputHandler(); }
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages_.push_back(text);
  }
  //! What it said, the first cause first ("joint limit: no effort" before
  //! "joint xml is not initialized correctly").
  std::string said() const {
    std::string text;
    for (const std::string& m : messages_) text += (text.empty() ? "" : "; ") + m;
    return text;
  }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  std::vector<std::string> messages_;
};

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  double x = 0, y = 0, z = 0, w = 1;
  pose.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

// `package://name/rest` through the map, else a folder `name` beside the
// URDF or in one of its parents; a relative path from the URDF's folder;
// `file://` stripped.
fs::path resolve_mesh(const fs::path& urdf, const std::string& uri, const UrdfOptions& options, const std::string& link) {
  const std::string package = "package://", file = "file://";
  if (uri.rfind(package, 0) == 0) {
    const std::string rest = uri.substr(package.size());
    const std::size_t slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    const fs::path inside = slash == std::string::npos ? fs::path() : fs::path(rest.substr(slash + 1));
    if (const auto it = options.packages.find(name); it != options.packages.end()) return it->second / inside;
    for (fs::path dir = fs::absolute(urdf).parent_path(); !dir.empty(); dir = dir.parent_path()) {
      if (fs::is_directory(dir / name)) return dir / name / inside;
      if (dir.filename() == name) return dir / inside;
      if (dir == dir.parent_path()) break;
    }
    fail(urdf, "link '" + link + "' has the collision mesh '" + uri + "', and package '" + name +
                   "' is not in the cell's robot.packages (add packages: {" + name + ": /path/to/" + name + "})");
  }
  fs::path path = uri.rfind(file, 0) == 0 ? fs::path(uri.substr(file.size())) : fs::path(uri);
  return path.is_absolute() ? path : fs::absolute(urdf).parent_path() / path;
}

// The link's collision shapes, carried by moving joint `joint` (-1: the
// base), `to_joint_frame` placing the link in that joint's frame.
void add_shapes(const fs::path& urdf, const urdf::Link& link, const UrdfOptions& options, int joint,
                const Eigen::Isometry3d& to_joint_frame, std::vector<LinkShape>& shapes) {
  for (const urdf::CollisionSharedPtr& collision : link.collision_array) {
    if (!collision || !collision->geometry) continue;
    LinkShape shape;
    shape.link = link.name;
    shape.joint = joint;
    shape.origin = to_joint_frame * to_isometry(collision->origin);
    const urdf::Geometry& g = *collision->geometry;
    switch (g.type) {
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(g);
        shape.kind = LinkShape::Kind::kBox;
        shape.size = Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z);
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(g);
        shape.kind = LinkShape::Kind::kCylinder;
        shape.size = Eigen::Vector3d(c.radius, c.radius, c.length);
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& s = static_cast<const urdf::Sphere&>(g);
        shape.kind = LinkShape::Kind::kSphere;
        shape.size = Eigen::Vector3d::Constant(s.radius);
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& m = static_cast<const urdf::Mesh&>(g);
        shape.kind = LinkShape::Kind::kMesh;
        shape.mesh = resolve_mesh(urdf, m.filename, options, link.name);
        shape.scale = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
        if (!fs::is_regular_file(shape.mesh)) {
          fail(urdf, "link '" + link.name + "' has the collision mesh '" + m.filename + "', resolved to " +
                         shape.mesh.string() + ", which is not a file");
        }
        break;
      }
    }
    if (shape.kind != LinkShape::Kind::kMesh && !(shape.size.minCoeff() > 0.0)) {
      fail(urdf, "link '" + link.name + "' has a collision shape with a size of zero or less");
    }
    shapes.push_back(std::move(shape));
  }
}

}  // namespace

SerialChain read_urdf_chain(const fs::path& urdf, const UrdfOptions& options) {
  std::error_code ec;
  if (!fs::is_regular_file(urdf, ec)) fail(urdf, "cannot be opened: it is not a file (is the cell's robot.urdf path right?)");
  if (fs::file_size(urdf, ec) > (std::uintmax_t{64} << 20)) fail(urdf, "is larger than 64 MB: not a URDF");
  std::ifstream in(urdf, std::ios::binary);
  if (!in) fail(urdf, "cannot be opened (is the cell's robot.urdf path right?)");
  std::ostringstream text;
  text << in.rdbuf();
  urdf::ModelInterfaceSharedPtr model;
  {
    CollectUrdfMessages messages;
    model = urdf::parseURDF(text.str());
    if (!model) {
      const std::string why = messages.said();
      fail(urdf, "is not a valid URDF" + (why.empty() ? std::string() : ": " + why));
    }
  }
  SerialChain chain;
  chain.name = model->getName();
  chain.source = urdf;
  for (const auto& [name, link] : model->links_) chain.links.push_back(name);
  chain.base_link = options.base_link.empty() ? model->getRoot()->name : options.base_link;
  const urdf::LinkConstSharedPtr base = model->getLink(chain.base_link);
  if (!base) fail(urdf, "has no link '" + chain.base_link + "' (the cell's robot.base_link)");
  chain.tip_link = options.tip_link;
  if (chain.tip_link.empty()) {
    // The one leaf below the base.
    urdf::LinkConstSharedPtr link = base;
    while (!link->child_links.empty()) {
      if (link->child_links.size() > 1) {
        fail(urdf, "link '" + link->name + "' branches into " + std::to_string(link->child_links.size()) +
                       " links: name the flange as the cell's robot.tip_link");
      }
      link = link->child_links.front();
    }
    chain.tip_link = link->name;
  }
  const urdf::LinkConstSharedPtr tip = model->getLink(chain.tip_link);
  if (!tip) fail(urdf, "has no link '" + chain.tip_link + "' (the cell's robot.tip_link)");

  // Walk up from the tip to the base: the joints between them, tip first.
  std::vector<urdf::JointConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr link = tip; link->name != chain.base_link;) {
    if (!link->parent_joint) {
      fail(urdf, "link '" + chain.tip_link + "' does not descend from link '" + chain.base_link +
                     "': no serial chain joins them");
    }
    path.push_back(link->parent_joint);
    link = model->getLink(link->parent_joint->parent_link_name);
  }
  std::reverse(path.begin(), path.end());

  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();  // fixed joints since the last moving one
  add_shapes(urdf, *base, options, -1, Eigen::Isometry3d::Identity(), chain.shapes);
  for (const urdf::JointConstSharedPtr& j : path) {
    const Eigen::Isometry3d origin = to_isometry(j->parent_to_joint_origin_transform);
    if (j->mimic) {
      fail(urdf, "joint '" + j->name + "' mimics joint '" + j->mimic->joint_name +
                     "': coverpath plans serial arms whose joints move independently");
    }
    switch (j->type) {
      case urdf::Joint::FIXED: {
        pending = pending * origin;
        // Rigidly on the last moving joint's link (or on the base).
        add_shapes(urdf, *model->getLink(j->child_link_name), options, chain.dof() - 1, pending, chain.shapes);
        continue;
      }
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC:
        break;
      default:
        fail(urdf, "joint '" + j->name + "' is " +
                       (j->type == urdf::Joint::FLOATING ? "floating" : j->type == urdf::Joint::PLANAR ? "planar" : "of an unknown type") +
                       ": a serial arm's joints are revolute, continuous or prismatic");
    }
    ChainJoint joint;
    joint.name = j->name;
    joint.child_link = j->child_link_name;
    joint.origin = pending * origin;
    pending = Eigen::Isometry3d::Identity();
    joint.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
    if (!(joint.axis.norm() > 0.0)) fail(urdf, "joint '" + j->name + "' has a zero axis");
    joint.axis.normalize();
    joint.prismatic = j->type == urdf::Joint::PRISMATIC;
    joint.continuous = j->type == urdf::Joint::CONTINUOUS;
    if (joint.continuous) {
      joint.lower = -2.0 * M_PI;
      joint.upper = 2.0 * M_PI;
    } else if (!j->limits) {
      fail(urdf, "joint '" + j->name + "' has no <limit>: a revolute or prismatic joint needs lower and upper");
    } else {
      joint.lower = j->limits->lower;
      joint.upper = j->limits->upper;
      if (!(joint.lower < joint.upper)) {
        fail(urdf, "joint '" + j->name + "' has the limits [" + std::to_string(joint.lower) + ", " +
                       std::to_string(joint.upper) + "]: lower must be below upper");
      }
    }
    joint.max_velocity = j->limits ? j->limits->velocity : 0.0;
    if (!(joint.max_velocity > 0.0)) {
      fail(urdf, "joint '" + j->name + "' has no velocity limit (<limit velocity=...>): the trajectory needs one");
    }
    joint.max_acceleration = options.default_acceleration;
    chain.joints.push_back(joint);
    add_shapes(urdf, *model->getLink(j->child_link_name), options, chain.dof() - 1, Eigen::Isometry3d::Identity(),
               chain.shapes);
  }
  chain.tip = pending;
  if (chain.dof() != 6 && chain.dof() != 7) {
    fail(urdf, "the chain from '" + chain.base_link + "' to '" + chain.tip_link + "' has " +
                   std::to_string(chain.dof()) + " moving joints; coverpath plans arms of 6 or 7");
  }
  return chain;
}

}  // namespace coverpath
