#include "coverpath/robot/cell.h"

#include "coverpath/robot/serial_chain.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace coverpath {
namespace {

Eigen::Matrix3d rpy_matrix(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Reads one YAML map, refusing keys it does not know and naming every problem
// by its dotted path ("tool.length").
class Reader {
 public:
  Reader(const std::filesystem::path& file, const YAML::Node& node, std::string prefix)
      : file_(file), node_(node), prefix_(std::move(prefix)) {
    if (!node_.IsMap()) fail("", "must be a mapping of keys to values");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    std::string where = prefix_ + key;
    if (key.empty() && !where.empty() && where.back() == '.') where.pop_back();  // the map itself
    throw CellError(file_.string() + ": " + (where.empty() ? "the file" : "'" + where + "'") + " " + problem +
                    "; see docs/robot.md for the cell format");
  }

  bool has(const std::string& key) {
    known_.insert(key);
    return static_cast<bool>(node_[key]);
  }
  YAML::Node node(const std::string& key) {
    known_.insert(key);
    return node_[key];
  }
  std::string path(const std::string& key) const { return prefix_ + key + "."; }

  double number(const std::string& key, double value, double lo, double hi, bool open_lo = false) {
    if (!has(key)) return value;
    double v = 0;
    try {
      v = node_[key].as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "must be a number");
    }
    if (!std::isfinite(v) || v > hi || v < lo || (open_lo && v == lo)) {
      std::ostringstream range;
      range << (open_lo ? "(" : "[") << lo << ", " << hi << "]";
      fail(key, "must lie in " + range.str() + ", not " + std::to_string(v));
    }
    return v;
  }
  int integer(const std::string& key, int value, int lo, int hi) {
    if (!has(key)) return value;
    int v = 0;
    try {
      v = node_[key].as<int>();
    } catch (const YAML::Exception&) {
      fail(key, "must be an integer");
    }
    if (v < lo || v > hi) fail(key, "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  bool boolean(const std::string& key, bool value) {
    if (!has(key)) return value;
    try {
      return node_[key].as<bool>();
    } catch (const YAML::Exception&) {
      fail(key, "must be true or false");
    }
  }
  std::string text(const std::string& key, const std::string& value) {
    if (!has(key)) return value;
    try {
      return node_[key].as<std::string>();
    } catch (const YAML::Exception&) {
      fail(key, "must be a string");
    }
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector(const std::string& key, const Eigen::Matrix<double, N, 1>& value) {
    if (!has(key)) return value;
    Eigen::Matrix<double, N, 1> v;
    numbers(key, v, "must be a list of " + std::to_string(N) + " numbers");
    return v;
  }
  // A list of as many numbers as `value` has (an arm's joints).
  Joints joints(const std::string& key, const Joints& value) {
    if (!has(key)) return value;
    Joints v(value.size());
    numbers(key, v, "must be a list of " + std::to_string(value.size()) + " numbers, one per joint");
    return v;
  }
  // The list at `key`, as many finite numbers as `v` holds, into v; `want`
  // says what it must be.
  template <class Vector>
  void numbers(const std::string& key, Vector& v, const std::string& want) {
    const YAML::Node n = node_[key];
    if (!n.IsSequence() || n.size() != static_cast<std::size_t>(v.size())) fail(key, want);
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      try {
        v[i] = n[static_cast<std::size_t>(i)].as<double>();
      } catch (const YAML::Exception&) {
        fail(key, want);
      }
      if (!std::isfinite(v[i])) fail(key, "must hold finite numbers");
    }
  }
  // A pose from `xyz` and `rpy` keys of this map.
  Eigen::Isometry3d pose() {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = rpy_matrix(vector<3>("rpy", Eigen::Vector3d::Zero()));
    t.translation() = vector<3>("xyz", Eigen::Vector3d::Zero());
    return t;
  }
  // Call last: every key must have been asked for.
  void done() const {
    for (const auto& entry : node_) {
      if (!entry.first.IsScalar()) fail("", "has a key that is a list or a map, not a name");
      const std::string key = entry.first.as<std::string>();
      if (!known_.contains(key)) {
        std::string list;
        for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
        fail(key, "is not a known key (known here: " + list + ")");
      }
    }
  }

 private:
  const std::filesystem::path& file_;
  YAML::Node node_;
  std::string prefix_;
  std::set<std::string> known_;
};

Obstacle read_obstacle(const std::filesystem::path& file, const YAML::Node& node, const std::string& prefix) {
  Reader r(file, node, prefix);
  Obstacle o;
  o.name = r.text("name", prefix.substr(0, prefix.size() - 1));
  o.pose = r.pose();
  const int shapes = int(r.has("box")) + int(r.has("cylinder")) + int(r.has("mesh"));
  if (shapes != 1) r.fail("", "needs exactly one of 'box', 'cylinder' or 'mesh'");
  if (r.has("box")) {
    o.shape = Obstacle::Shape::kBox;
    o.size = r.vector<3>("box", Eigen::Vector3d::Zero());
    if ((o.size.array() <= 0).any()) r.fail("box", "needs three positive edge lengths in metres");
  } else if (r.has("cylinder")) {
    o.shape = Obstacle::Shape::kCylinder;
    Reader c(file, r.node("cylinder"), r.path("cylinder"));
    o.radius = c.number("radius", 0.0, 0.0, 100.0, true);
    o.length = c.number("length", 0.0, 0.0, 100.0, true);
    if (o.radius <= 0 || o.length <= 0) c.fail("", "needs a positive 'radius' and 'length' in metres");
    c.done();
  } else {
    o.shape = Obstacle::Shape::kMesh;
    std::filesystem::path mesh = r.text("mesh", "");
    if (mesh.is_relative()) mesh = file.parent_path() / mesh;
    const std::string units = r.text("units", "m");
    if (units == "auto" || std::find(unit_names().begin(), unit_names().end(), units) == unit_names().end()) {
      r.fail("units", "must be m, mm, cm or in");
    }
    o.mesh_file = mesh;
    try {
      o.mesh = read_mesh(mesh, {.units = parse_units(units)}).mesh;
    } catch (const Error& e) {
      r.fail("mesh", std::string("could not be read: ") + e.what());
    }
  }
  r.done();
  return o;
}

}  // namespace

std::vector<LinkCapsule> ur_link_capsules(const ArmModel& m) {
  // Sizes from the UR3e's published dimension drawings: base Ø128 mm,
  // shoulder offset 120 mm, elbow offset 93 mm, tubes enveloped by Ø94 /
  // Ø80 mm, wrists Ø64 mm. Capsules envelope each link. The lengths along
  // the arm are the model's own (a2, a3, d1, d4–d6); the joints' girth and
  // the offsets across the arm scale with its wrist (d5), not its reach: the
  // UR10e's base is Ø190 mm, 1.48 times the UR3e's, for 1.40 times the d5
  // and 2.5 times the reach (scaled by reach, its wrist capsules met at home).
  const double s = m.d5 / 0.08535;
  const double shoulder = 0.120 * s, forearm_z = shoulder - 0.093 * s;
  const double r_base = 0.064 * s, r_upper = 0.047 * s, r_fore = 0.040 * s, r_wrist = 0.032 * s;
  using V = Eigen::Vector3d;
  return {
      {"base", 0, V(0, 0, 0.02), V(0, 0, m.d1 - r_upper), r_base},
      {"shoulder", 1, V(0, 0, -0.05 * s), V(0, 0, shoulder), r_upper},
      {"upper_arm", 2, V(-m.a2, 0, shoulder), V(0, 0, shoulder), r_upper},
      {"elbow", 2, V(0, 0, forearm_z), V(0, 0, shoulder), r_fore},
      {"forearm", 3, V(-m.a3, 0, forearm_z), V(0, 0, forearm_z), r_fore},
      {"wrist1", 3, V(0, 0, forearm_z), V(0, 0, m.d4), r_wrist},
      {"wrist2", 4, V(0, 0, -0.5 * r_wrist), V(0, 0, m.d5), r_wrist},
      {"wrist3", 5, V(0, 0, 0), V(0, 0, m.d6 - r_wrist), r_wrist},
  };
}

Eigen::Isometry3d Cell::part_pose(const TriMesh& part) const {
  const Eigen::Matrix3d r = rpy_matrix(part_rpy_rad);
  // The bounding box of the rotated part itself (not the rotated box of the
  // part, whose corners would leave a turned part floating above its holder):
  // its bottom centre goes to part_position_m. Only vertices faces use count.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (std::int32_t f = 0; f < part.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = r * part.vertex(part.faces()(f, k));
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  const Eigen::Vector3d bottom_centre(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), lo.z());
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = part_position_m - bottom_centre;
  return t;
}

Cell default_cell() {
  Cell cell;
  Obstacle table;
  table.name = "table";
  table.shape = Obstacle::Shape::kBox;
  table.size = {1.2, 1.2, 0.05};
  table.pose.translation() = Eigen::Vector3d(0, 0, -0.025);
  cell.obstacles.push_back(table);
  return cell;
}

Cell Cell::in_setup(const Setup& setup) const {
  Cell cell = *this;
  cell.part_rpy_rad = setup.rpy_rad;
  cell.part_position_m += setup.offset_m;
  cell.setups.clear();
  cell.setup_search.enabled = false;
  return cell;
}

namespace {

void read_placement(const std::filesystem::path& path, Reader& r, Cell& cell) {
  if (!r.has("placement")) return;
  Reader s(path, r.node("placement"), "placement.");
  PlacementSearch& p = cell.placement;
  p.radius_m = s.vector<2>("radius", p.radius_m);
  if (p.radius_m.x() < 0.0 || p.radius_m.y() < 0.0 || (p.radius_m.y() != 0.0 && p.radius_m.y() <= p.radius_m.x())) {
    s.fail("radius", "must be [inner, outer] metres with 0 <= inner < outer (outer 0: most of the arm's reach)");
  }
  p.azimuth_rad = s.vector<2>("azimuth", p.azimuth_rad);
  if (!(p.azimuth_rad.y() > p.azimuth_rad.x()) || p.azimuth_rad.y() - p.azimuth_rad.x() > 2.0 * M_PI + 1e-9) {
    s.fail("azimuth", "must be [from, to] radians with from < to, at most a turn apart");
  }
  p.radii = s.integer("radii", p.radii, 1, 50);
  p.azimuths = s.integer("azimuths", p.azimuths, 1, 100);
  p.refine_evaluations = s.integer("refine_evaluations", p.refine_evaluations, 0, 1000);
  s.done();
}

void read_setups(const std::filesystem::path& path, Reader& r, Cell& cell) {
  if (r.has("setup_search")) {
    Reader s(path, r.node("setup_search"), "setup_search.");
    cell.setup_search.resting_poses = s.integer("resting_poses", cell.setup_search.resting_poses, 1, 64);
    cell.setup_search.turns = s.integer("turns", cell.setup_search.turns, 1, 36);
    cell.setup_search.max_setups = s.integer("max_setups", cell.setup_search.max_setups, 1, 16);
    s.done();
  }
  if (!r.has("setups")) return;
  const YAML::Node node = r.node("setups");
  if (node.IsScalar() && node.as<std::string>() == "auto") {
    cell.setup_search.enabled = true;
    return;
  }
  if (!node.IsSequence() || node.size() == 0) {
    r.fail("setups", "must be 'auto' or a non-empty list of {rpy: [r, p, y], offset: [x, y, z]}");
  }
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string prefix = "setups[" + std::to_string(i) + "].";
    Reader s(path, node[i], prefix);
    Setup setup;
    setup.rpy_rad = s.vector<3>("rpy", cell.part_rpy_rad);
    setup.offset_m = s.vector<3>("offset", Eigen::Vector3d::Zero());
    setup.label = s.text("name", "setup " + std::to_string(i + 1) + " of the cell file");
    s.done();
    cell.setups.push_back(setup);
  }
}

}  // namespace

namespace {
CellFile read_cell_keys(const std::filesystem::path& path, const YAML::Node& root);
}  // namespace

Cell read_cell(const std::filesystem::path& path) { return read_cell_file(path).cell; }

CellFile read_cell_file(const std::filesystem::path& path) {
  YAML::Node root;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw CellError(path.string() + ": the cell file does not exist or is not a file; check the --cell path");
  }
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw CellError(path.string() + ": not valid YAML (" + e.what() + "); see docs/robot.md for the cell format");
  }
  try {
    return read_cell_keys(path, root);
  } catch (const YAML::Exception& e) {
    // A node of an unexpected kind deep in the file (a map where a list
    // belongs): yaml-cpp names the line and column.
    throw CellError(path.string() + ": " + e.what() + "; see docs/robot.md for the cell format");
  }
}

namespace {

// A file named in the cell: relative to the cell file's folder.
std::filesystem::path beside(const std::filesystem::path& cell_file, const std::string& name) {
  const std::filesystem::path p(name);
  return p.is_absolute() || cell_file.empty() ? p : cell_file.parent_path() / p;
}

// `robot: {urdf, base_link, tip_link, packages, ik, max_acceleration,
// disable_collisions, srdf}`: any 6- or 7-joint arm from its URDF.
void read_urdf_robot(const std::filesystem::path& path, Reader& r, Cell& cell) {
  Reader a(path, r.node("robot"), "robot.");
  const std::string urdf = a.text("urdf", "");
  if (urdf.empty()) a.fail("urdf", "is missing: name the arm's URDF file (or give robot: ur3e, ur5e or ur10e)");
  UrdfOptions options;
  options.base_link = a.text("base_link", "");
  options.tip_link = a.text("tip_link", "");
  options.default_acceleration = a.number("max_acceleration", options.default_acceleration, 0.0, 1000.0, true);
  if (a.has("packages")) {
    const YAML::Node packages = a.node("packages");
    if (!packages.IsMap()) a.fail("packages", "must map package names to folders ({name: path})");
    for (const auto& entry : packages) {
      if (!entry.first.IsScalar() || !entry.second.IsScalar()) a.fail("packages", "must map package names to folders");
      options.packages[entry.first.as<std::string>()] = beside(path, entry.second.as<std::string>());
    }
  }
  const std::string ik = a.text("ik", "numeric");
  std::vector<std::pair<std::string, std::string>> disabled;
  if (a.has("disable_collisions")) {
    const YAML::Node list = a.node("disable_collisions");
    if (!list.IsSequence()) a.fail("disable_collisions", "must be a list of [link, link] pairs");
    for (const YAML::Node& pair : list) {
      if (!pair.IsSequence() || pair.size() != 2 || !pair[0].IsScalar() || !pair[1].IsScalar()) {
        a.fail("disable_collisions", "must be a list of [link, link] pairs");
      }
      disabled.emplace_back(pair[0].as<std::string>(), pair[1].as<std::string>());
    }
  }
  const std::string srdf = a.text("srdf", "");
  a.done();
  auto chain = std::make_shared<const SerialChain>(read_urdf_chain(beside(path, urdf), options));
  cell.robot = arm_from_urdf(chain, ik == "numeric" ? std::string() : ik);
  cell.links = urdf_link_capsules(*chain);
  cell.allowed_contacts = always_touching(cell.robot, cell.links);
  // A link's bodies are named after it: "link", "link#2", ...
  auto of = [](const LinkCapsule& body, const std::string& link) {
    return body.name == link || body.name.rfind(link + "#", 0) == 0;
  };
  auto has_link = [&](const std::string& link) {
    return std::any_of(cell.links.begin(), cell.links.end(), [&](const LinkCapsule& c) { return of(c, link); });
  };
  for (const auto& [x, y] : disabled) {
    for (const std::string& link : {x, y}) {
      if (!has_link(link)) a.fail("disable_collisions", "names '" + link + "', which is no link with collision shapes on the chain");
    }
  }
  // An SRDF names pairs of the whole robot (a gripper's, links without
  // shapes): those of two bodies on the chain count.
  if (!srdf.empty()) {
    for (const auto& [x, y] : read_srdf_disabled_pairs(beside(path, srdf), *chain)) {
      if (has_link(x) && has_link(y)) disabled.emplace_back(x, y);
    }
  }
  // Every body of the two links of a pair is allowed.
  for (const auto& [x, y] : disabled) {
    for (const LinkCapsule& c : cell.links) {
      for (const LinkCapsule& d : cell.links) {
        if (of(c, x) && of(d, y)) cell.allowed_contacts.emplace_back(c.name, d.name);
      }
    }
  }
  // Home: all joints at zero, brought inside the limits.
  cell.home = Joints::Zero(cell.robot.dof());
  for (int j = 0; j < cell.robot.dof(); ++j) cell.home[j] = std::clamp(0.0, cell.robot.lower[j], cell.robot.upper[j]);
}

CellFile read_cell_keys(const std::filesystem::path& path, const YAML::Node& root) {
  CellFile file{default_cell(), RobotOptions{}};
  Cell& cell = file.cell;
  RobotOptions& robot = file.robot;
  cell.source = path;
  if (root.IsNull()) return file;  // an empty file: the defaults
  Reader r(path, root, "");
  if (r.has("robot") && r.node("robot").IsMap()) {
    read_urdf_robot(path, r, cell);
  } else {
    try {
      cell.robot = ur_model(r.text("robot", cell.robot.name));
    } catch (const OptionError& e) {
      r.fail("robot", e.what());
    }
    cell.links = ur_link_capsules(cell.robot);
  }
  cell.collision_margin_m = r.number("collision_margin_m", cell.collision_margin_m, 0.0, 0.1);
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();  // the robot base in the world
  if (r.has("base")) {
    Reader b(path, r.node("base"), "base.");
    base = b.pose();
    b.done();
  }
  if (r.has("part")) {
    Reader p(path, r.node("part"), "part.");
    if (p.has("position") && p.node("position").IsScalar()) {
      if (p.node("position").as<std::string>() != "auto") p.fail("position", "must be [x, y, z] or auto");
      cell.placement.enabled = true;
    } else {
      cell.part_position_m = p.vector<3>("position", cell.part_position_m);
    }
    cell.part_rpy_rad = p.vector<3>("rpy", cell.part_rpy_rad);
    cell.holder = p.boolean("holder", cell.holder);
    cell.holder_size_m = p.vector<2>("holder_size", cell.holder_size_m);
    if ((cell.holder_size_m.array() <= 0).any()) p.fail("holder_size", "needs two positive lengths in metres");
    p.done();
  }
  if (r.has("tool")) {
    Reader t(path, r.node("tool"), "tool.");
    cell.tool.length_m = t.number("length", cell.tool.length_m, 0.0, 2.0, true);
    cell.tool.radius_m = t.number("radius", cell.tool.radius_m, 0.0, 0.5, true);
    t.done();
  }
  if (r.has("obstacles")) {
    const YAML::Node list = r.node("obstacles");
    if (!list.IsSequence() && !list.IsNull()) r.fail("obstacles", "must be a list (give [] for none)");
    cell.obstacles.clear();
    for (std::size_t i = 0; list.IsSequence() && i < list.size(); ++i) {
      Obstacle o = read_obstacle(path, list[i], "obstacles[" + std::to_string(i) + "].");
      o.pose = base.inverse() * o.pose;  // given in the world; kept in the base frame
      cell.obstacles.push_back(std::move(o));
    }
  } else {
    for (Obstacle& o : cell.obstacles) o.pose = base.inverse() * o.pose;
  }
  read_setups(path, r, cell);
  read_placement(path, r, cell);
  robot.theta_r_rad = r.number("theta_r", robot.theta_r_rad, 0.0, M_PI / 2, true);
  robot.rotation_steps = r.integer("rotation_steps", robot.rotation_steps, 1, 360);
  robot.free_roll = r.boolean("free_roll", robot.free_roll);
  robot.order_by_joint_time = r.boolean("order_by_joint_time", robot.order_by_joint_time);
  cell.dwell_s = r.number("dwell_s", cell.dwell_s, 0.0, 3600.0);
  cell.speed_scale = r.number("speed_scale", cell.speed_scale, 0.0, 1.0, true);
  cell.home = r.joints("home", cell.home);
  robot.check_step_rad = r.number("check_step_rad", robot.check_step_rad, 1e-4, 0.2);
  robot.blend_rad = r.number("blend_rad", robot.blend_rad, 0.0, 1.0);
  robot.planner_time_s = r.number("planner_time_s", robot.planner_time_s, 0.01, 600.0);
  robot.planner_checks = r.integer("planner_checks", robot.planner_checks, 100, 100000000);
  robot.insertion_searches = r.integer("insertion_searches", robot.insertion_searches, 0, 1000000);
  robot.planner_range_rad = r.number("planner_range_rad", robot.planner_range_rad, 0.0, 10.0);
  robot.seed = static_cast<std::uint64_t>(r.integer("seed", static_cast<int>(robot.seed), 0, 1 << 30));
  r.done();
  for (int j = 0; j < cell.robot.dof(); ++j) {
    if (cell.home[j] < cell.robot.lower[j] || cell.home[j] > cell.robot.upper[j]) {
      r.fail("home", "joint " + std::to_string(j + 1) + " is outside the arm's limits");
    }
  }
  return file;
}

}  // namespace

}  // namespace coverpath
