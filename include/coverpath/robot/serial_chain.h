#pragma once
//! \file serial_chain.h
//! Any serial arm as a chain of revolute and prismatic joints: read from its
//! URDF (read_urdf_chain), forward kinematics, the geometric Jacobian, and a
//! numeric inverse kinematics that returns several distinct solutions per
//! pose (solve_ik) for 6- and 7-axis arms.
//!
//! Frames: the chain's base is the URDF's `base_link` and its tip the
//! `tip_link` (the flange the tool is mounted on); SI units, REP-103.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace coverpath {

using JointVector = Eigen::VectorXd;  //!< one value per moving joint (rad, or m for a prismatic joint)

//! A moving joint. Its frame is the previous joint's frame times `origin`
//! (fixed joints between them folded in); the joint moves its child link
//! about (or along) `axis`, in its own frame.
struct ChainJoint {
  std::string name;
  std::string child_link;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  //!< unit
  bool prismatic = false;
  bool continuous = false;  //!< a URDF `continuous` joint: given limits of ±2π
  double lower = 0.0, upper = 0.0;  //!< position limits
  double max_velocity = 0.0;        //!< rad/s (m/s)
  double max_acceleration = 0.0;    //!< rad/s² (m/s²)
};

//! One `<collision>` element of a link, placed in the frame of the moving
//! joint that carries the link (chain_frames()[joint]), or in the base frame
//! for the base and the links fixed to it.
struct LinkShape {
  enum class Kind { kBox, kCylinder, kSphere, kMesh };
  std::string link;
  int joint = -1;  //!< the carrying moving joint; -1: the base
  Kind kind = Kind::kBox;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  //!< URDF shapes are centred: a cylinder along its z
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  //!< box: edges; cylinder: radius, radius, length; sphere: radius
  std::filesystem::path mesh;                       //!< mesh: the resolved file
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  //!< mesh: its scale
};

struct SerialChain {
  std::string name;  //!< the URDF's robot name
  std::filesystem::path source;
  std::string base_link, tip_link;
  std::vector<ChainJoint> joints;
  //! The last moving joint's frame → tip_link (the fixed joints after it).
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
  //! Collision shapes of base_link and of every link on the chain, from the
  //! base out (the tip's links included).
  std::vector<LinkShape> shapes;
  //! Every link the URDF names, on the chain or not.
  std::vector<std::string> links;

  int dof() const { return static_cast<int>(joints.size()); }
  JointVector lower() const;
  JointVector upper() const;
};

//! What read_urdf_chain needs besides the file.
struct UrdfOptions {
  std::string base_link;  //!< empty: the URDF's root link
  std::string tip_link;   //!< empty: the one leaf below base_link (an error when there are several)
  //! `package://name/...` resolves to packages[name]/...; without an entry,
  //! to a folder `name` beside or above the URDF.
  std::map<std::string, std::filesystem::path> packages;
  //! URDF limits carry no acceleration: this one (rad/s², m/s²) is used.
  double default_acceleration = 5.0;
};

//! Reads the chain from `base_link` to `tip_link` of a URDF (urdfdom).
//! Throws CellError naming the file and the element for a file that does
//! not parse, a missing link, a tip that does not descend from the base, a
//! floating, planar or mimic joint on the chain, a chain of other than 6 or 7
//! moving joints, a moving joint without limits, and a collision mesh that
//! does not resolve to a file.
SerialChain read_urdf_chain(const std::filesystem::path& urdf, const UrdfOptions& options = {});

//! The link pairs an SRDF's `<disable_collisions>` elements name (MoveIt's
//! semantic description: pairs never, always or adjacently in contact).
//! Throws CellError naming the file and line for a file that is missing or
//! not well-formed, a root other than `<robot>`, another robot's name, an
//! element without link1 or link2, and a link that `chain`'s URDF lacks.
std::vector<std::pair<std::string, std::string>> read_srdf_disabled_pairs(const std::filesystem::path& srdf,
                                                                          const SerialChain& chain);

//! The tip's pose in the base frame.
Eigen::Isometry3d chain_fk(const SerialChain& chain, const JointVector& q);

//! Every moving joint's frame (at its value), then the tip: dof() + 1 poses.
std::vector<Eigen::Isometry3d> chain_frames(const SerialChain& chain, const JointVector& q);

//! The 6 × dof geometric Jacobian of the tip in the base frame: rows 0–2
//! linear velocity, 3–5 angular velocity.
Eigen::Matrix<double, 6, Eigen::Dynamic> chain_jacobian(const SerialChain& chain, const JointVector& q);

struct IkOptions {
  //! A solution's tip within this of the target (m, and rad of rotation).
  double position_tolerance_m = 1e-10;
  double orientation_tolerance_rad = 1e-10;
  //! Solutions to look for; each differs from the others by more than
  //! `distinct_rad` in some joint.
  int max_solutions = 1;
  double distinct_rad = 0.1;
  //! Starts tried: the seeds given, then random joint vectors within the
  //! limits. Each start runs damped least squares and, when that stalls
  //! (every sqp_after_stalls-th time), an SQP on the joint-limited problem
  //! (NLopt SLSQP) from the same start.
  int max_starts = 100;
  int dls_iterations = 25;
  int sqp_evaluations = 150;
  //! The SQP runs at every this many starts where damped least squares
  //! stalled (a fresh start is often cheaper than rescuing a stalled one).
  int sqp_after_stalls = 4;
  std::uint64_t seed = 1;  //!< the random starts' generator: same seed, same solutions
};

struct IkResult {
  std::vector<JointVector> solutions;  //!< within the limits, in the order found
  int starts = 0;      //!< starts tried
  int by_dls = 0;      //!< solutions damped least squares reached alone
  int by_sqp = 0;      //!< solutions the SQP reached (then polished by DLS)
};

//! Joint vectors spread over a chain's limits, with their tips' poses: the
//! ones whose tips lie nearest a target are starts from which damped least
//! squares converges far more often than from random ones (a nearest-
//! neighbour warm start). Deterministic for a given seed; thread-safe.
class IkSeedLibrary {
 public:
  IkSeedLibrary(const SerialChain& chain, int size = 1024, std::uint64_t seed = 1);
  //! The `count` entries nearest `target`: by position, and by rotation
  //! weighted by the chain's reach (a radian counts as a tenth of it).
  std::vector<JointVector> nearest(const Eigen::Isometry3d& target, int count) const;
  int size() const { return static_cast<int>(q_.size()); }

 private:
  std::vector<JointVector> q_;
  std::vector<Eigen::Vector3d> position_;
  std::vector<Eigen::Matrix3d> rotation_;
  double weight_ = 0.0;  // m² per (1 − cos θ) of rotation
};

//! Numeric inverse kinematics of `target` (tip in the base frame). Seeds
//! (neighbouring viewpoints' solutions, say) are tried first, so solutions
//! near them come first and sequences stay smooth. Deterministic.
IkResult solve_ik(const SerialChain& chain, const Eigen::Isometry3d& target, std::span<const JointVector> seeds = {},
                  const IkOptions& options = {});

}  // namespace coverpath
