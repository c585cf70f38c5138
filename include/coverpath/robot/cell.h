#pragma once
//! \file cell.h
//! The robot cell: which arm, where it and the part stand, the tool, the
//! obstacles and the planning parameters. Read from a YAML file (`--cell`);
//! `default_cell()` reproduces the paper's set-up (§III-B): a UR3e on a table,
//! the part's bounding-box bottom centre at (0.24, 0.20, 0.08) m from the base.
//! Every length in metres, every angle in radians, frames REP-103.

#include "coverpath/core/tri_mesh.h"
#include "coverpath/robot/kinematics.h"
#include "coverpath/robot/robot_options.h"

#include <Eigen/Geometry>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace coverpath {

//! A capsule fixed to one of the arm's DH frames (0 = base .. 6 = flange):
//! the segment from `a` to `b` in that frame, swept by `radius`.
//! The exact shape of a URDF body whose capsule only envelopes it loosely:
//! a box or a mesh (a sphere is its capsule, and a cylinder's capsule only
//! reaches past its ends). The checker tests it, as an FCL box or BVH, where
//! the capsule touches something.
struct ExactShape {
  enum class Kind { kBox, kMesh };
  Kind kind = Kind::kBox;
  //! The shape's frame in the body's frame: the box's centre and axes, or
  //! the mesh's own frame.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  //!< box: its edges
  std::shared_ptr<const TriMesh> mesh;              //!< mesh: scaled, in metres
};

struct LinkCapsule {
  std::string name;
  int frame = 0;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0.0;
  //! A URDF arm's link (0 the base, k after joint k): bodies of the same or
  //! adjacent links are not checked against each other. -1: a UR capsule,
  //! whose neighbours are the capsules listed next to it.
  int link = -1;
  //! A box or mesh body's own shape, inside the capsule; none: the capsule is the body.
  std::shared_ptr<const ExactShape> exact;
};

//! The arm's collision geometry: capsules that envelope the links of the
//! published dimension drawings (approximate; see docs/robot.md).
std::vector<LinkCapsule> ur_link_capsules(const ArmModel& model);

struct SerialChain;
//! A URDF arm's collision geometry: each `<collision>` shape (box, cylinder,
//! sphere, mesh) enveloped by a capsule in the joint_frames() frame that
//! carries it, a box or mesh with its exact shape too (arm_geometry.cpp).
//! Throws CellError for a mesh that does not read.
std::vector<LinkCapsule> urdf_link_capsules(const SerialChain& chain);
//! Pairs of capsules (by name) of non-adjacent links that touch in at least
//! 95 % of `samples` random configurations within the limits: their contact
//! is the arm's design, not a collision.
std::vector<std::pair<std::string, std::string>> always_touching(const ArmModel& arm,
                                                                 const std::vector<LinkCapsule>& capsules,
                                                                 int samples = 500);

struct Obstacle {
  enum class Shape { kBox, kCylinder, kMesh };
  std::string name;
  Shape shape = Shape::kBox;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  //!< in the robot base frame; the shape's centre
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          //!< box edge lengths
  double radius = 0.0, length = 0.0;                        //!< cylinder, axis along local z
  std::filesystem::path mesh_file;                          //!< mesh obstacle (read in metres)
  TriMesh mesh;
};

struct Tool {
  double length_m = 0.15;  //!< nozzle, a cylinder on the flange axis; the TCP is its tip
  double radius_m = 0.01;
};

//! One pose of the part on its holder.
struct Setup {
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();   //!< the part's rotation (in place of part.rpy)
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  //!< added to part.position
  //! How it came about, for the operator: "as the cell places it", or the
  //! resting side and the turn about the vertical that `auto` chose.
  std::string label;
  double tipping_angle_rad = 0.0;  //!< `auto`: how far the part tilts before it tips over (0: not a resting pose)
};

//! `setups: auto`: the candidates are the cell's own placement and the
//! part's most stable resting poses, each turned about the vertical; the
//! planner keeps the fewest that together reach every viewpoint any of them
//! reaches (docs/robot.md).
struct SetupSearch {
  bool enabled = false;
  int resting_poses = 6;  //!< the most stable resting poses tried
  int turns = 4;          //!< turns about the vertical per resting pose (360°/turns apart)
  int max_setups = 3;     //!< at most this many are kept
};

//! `part.position: auto`: the planner searches where on the table the part
//! stands, per setup, inside a ring sector about the base's z axis at the
//! cell's part height: the most viewpoints reached first, then the least
//! arm swing from home (docs/robot.md).
struct PlacementSearch {
  bool enabled = false;
  //! Distance of the part's bottom centre from the base axis (m); 0 stands
  //! for 0.5·(|a2| + |a3|) inside (closer in, the arm folds on itself and
  //! its moves get slow and blocked) and 0.9·(|a2| + |a3|) outside.
  Eigen::Vector2d radius_m{0.0, 0.0};
  Eigen::Vector2d azimuth_rad{-1.5707963267948966, 1.5707963267948966};  //!< about z, from the base's x axis
  int radii = 4, azimuths = 7;  //!< the coarse grid
  int refine_evaluations = 16;  //!< then a Nelder–Mead refinement (NLopt) from the grid's best
};

struct Cell {
  std::filesystem::path source;  //!< the file it was read from (empty: the default)
  ArmModel robot = ur_model("ur3e");
  std::vector<LinkCapsule> links = ur_link_capsules(robot);
  //! Pairs of `links` (by name) never checked against each other: a URDF
  //! arm's always-touching pairs, and the cell's robot.disable_collisions.
  std::vector<std::pair<std::string, std::string>> allowed_contacts;
  double collision_margin_m = 0.005;  //!< added to every capsule and the tool
  //! The part's placement: its bounding-box bottom centre goes here, in the
  //! robot base frame, after rotating the part by `part_rpy_rad` (roll, pitch,
  //! yaw about fixed x, y, z).
  Eigen::Vector3d part_position_m{0.24, 0.20, 0.08};
  Eigen::Vector3d part_rpy_rad = Eigen::Vector3d::Zero();
  PlacementSearch placement;  //!< `part.position: auto`
  //! A box holder from the table up to 1 mm below the part's lowest point, under its centre.
  bool holder = true;
  Eigen::Vector2d holder_size_m{0.04, 0.04};
  Tool tool;
  std::vector<Obstacle> obstacles;  //!< default: a table top whose surface is z = 0
  double dwell_s = 0.5;
  double speed_scale = 1.0;  //!< (0, 1]: scales the velocity and acceleration limits
  //! The arm's configuration at the start and end (dof() values).
  Joints home = (Joints(6) << 0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966,
                 -1.5707963267948966, 0.0).finished();
  //! The poses of the part on its holder, one after another: the operator
  //! turns the part between them, and each gets its own trajectory. Empty:
  //! one setup, as `part_rpy_rad` and `part_position_m` say.
  std::vector<Setup> setups;
  SetupSearch setup_search;  //!< `setups: auto`: the planner chooses them

  //! The part's frame → robot base frame: the part rotated by part_rpy_rad,
  //! the bounding box of the rotated part's bottom centre at part_position_m.
  Eigen::Isometry3d part_pose(const TriMesh& part) const;
  //! This cell with the part as `setup` places it (and no setups of its own).
  Cell in_setup(const Setup& setup) const;
};

//! The cell of §III-B with a table (a 1.2 × 1.2 × 0.05 m slab under z = 0).
Cell default_cell();

//! A cell file: the physical cell and the planner's settings it may carry.
struct CellFile {
  Cell cell;
  RobotOptions robot;
};

//! Reads a YAML cell file over the defaults (every key optional). Throws
//! CellError naming the file and key for a missing file, bad YAML, an unknown
//! key or a bad value. Mesh obstacles are read with read_mesh.
CellFile read_cell_file(const std::filesystem::path& path);
//! read_cell_file's cell alone.
Cell read_cell(const std::filesystem::path& path);

}  // namespace coverpath
