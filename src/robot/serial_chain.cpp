// Kinematics of a serial chain: FK, the geometric Jacobian and numeric IK
// (damped least squares, with an SQP on the joint-limited problem when it
// stalls, over seeded and random starts). The chain comes from a URDF
// (urdf_chain.cpp); the UR closed form (kinematics.cpp) is its oracle in the
// tests, as KDL's FK is.
#include "coverpath/robot/serial_chain.h"

#include <Eigen/Cholesky>
#include <nlopt.hpp>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <cmath>
#include <random>

namespace coverpath {
namespace {

Eigen::Isometry3d joint_motion(const ChainJoint& joint, double q) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  if (joint.prismatic) {
    m.translation() = joint.axis * q;
  } else {
    m.linear() = Eigen::AngleAxisd(q, joint.axis).toRotationMatrix();
  }
  return m;
}

// The IK's working types: at most kMaxDof joints, held without allocation.
constexpr int kMaxDof = 8;
using Q = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxDof, 1>;
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxDof>;

// A rigid transform as its rotation and translation: composing these is a
// third of the work of Isometry3d's 4×4 products.
struct Rigid {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Rigid() = default;
  explicit Rigid(const Eigen::Isometry3d& t) : r(t.linear()), p(t.translation()) {}
  void then(const Eigen::Isometry3d& t) {
    const Eigen::Matrix3d r2 = t.linear();  // contiguous: the 3×3 product unrolls
    const Eigen::Vector3d p2 = t.translation();
    p += r * p2;
    r = r * r2;
  }
};

// The rotation by q about the unit axis a (Rodrigues).
Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& a, double q) {
  const double s = std::sin(q), c = std::cos(q), v = 1.0 - c;
  Eigen::Matrix3d m;
  m << c + a.x() * a.x() * v, a.x() * a.y() * v - a.z() * s, a.x() * a.z() * v + a.y() * s,  //
      a.y() * a.x() * v + a.z() * s, c + a.y() * a.y() * v, a.y() * a.z() * v - a.x() * s,   //
      a.z() * a.x() * v - a.y() * s, a.z() * a.y() * v + a.x() * s, c + a.z() * a.z() * v;
  return m;
}

// The tip's error towards the target, in the base frame: position, then the
// rotation vector taking the tip's orientation to the target's.
using Error6 = Eigen::Matrix<double, 6, 1>;
Error6 pose_error(const Rigid& tip, const Rigid& target) {
  Error6 e;
  e.head<3>() = target.p - tip.p;
  const Eigen::AngleAxisd turn(Eigen::Matrix3d(target.r * tip.r.transpose()));
  e.tail<3>() = turn.angle() * turn.axis();
  return e;
}

// FK and the Jacobian in one pass.
template <class Vector>
Rigid fk_and_jacobian(const SerialChain& chain, const Vector& q, Jacobian& jacobian) {
  const int n = chain.dof();
  jacobian.resize(6, n);
  Rigid t;
  std::array<Eigen::Vector3d, kMaxDof> axes, points;
  for (int i = 0; i < n; ++i) {
    const ChainJoint& joint = chain.joints[static_cast<std::size_t>(i)];
    t.then(joint.origin);
    axes[static_cast<std::size_t>(i)] = t.r * joint.axis;
    points[static_cast<std::size_t>(i)] = t.p;
    if (joint.prismatic) {
      t.p += axes[static_cast<std::size_t>(i)] * q[i];
    } else {
      t.r = t.r * axis_rotation(joint.axis, q[i]);
    }
  }
  t.then(chain.tip);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& z = axes[static_cast<std::size_t>(i)];
    if (chain.joints[static_cast<std::size_t>(i)].prismatic) {
      jacobian.col(i) << z, Eigen::Vector3d::Zero();
    } else {
      jacobian.col(i) << z.cross(t.p - points[static_cast<std::size_t>(i)]), z;
    }
  }
  return t;
}

bool converged(const Error6& e, const IkOptions& o) {
  return e.head<3>().norm() <= o.position_tolerance_m && e.tail<3>().norm() <= o.orientation_tolerance_rad;
}

template <class Vector>
void clamp_to_limits(const SerialChain& chain, Vector& q) {
  for (int i = 0; i < chain.dof(); ++i) {
    const ChainJoint& j = chain.joints[static_cast<std::size_t>(i)];
    q[i] = std::clamp(q[i], j.lower, j.upper);
  }
}

// Levenberg–Marquardt damped least squares from q, inside the limits.
// Returns whether it converged; q holds where it ended.
bool damped_least_squares(const SerialChain& chain, const Rigid& target, Q& q, const IkOptions& o, int iterations) {
  Jacobian jacobian, trial_jacobian;
  Rigid tip = fk_and_jacobian(chain, q, jacobian);
  Error6 e = pose_error(tip, target);
  double cost = e.squaredNorm();
  double lambda = 1e-4;
  for (int it = 0; it < iterations; ++it) {
    if (converged(e, o)) return true;
    // J Jᵀ + λI column by column (fixed-size rank-one updates), positive
    // definite for λ > 0: Cholesky.
    Eigen::Matrix<double, 6, 6> damped = lambda * Eigen::Matrix<double, 6, 6>::Identity();
    for (Eigen::Index c = 0; c < jacobian.cols(); ++c) {
      const Error6 column = jacobian.col(c);
      damped.noalias() += column * column.transpose();
    }
    const Error6 y = damped.llt().solve(e);
    Q trial = q;
    for (Eigen::Index c = 0; c < jacobian.cols(); ++c) trial[c] += jacobian.col(c).dot(y);
    clamp_to_limits(chain, trial);
    const Rigid trial_tip = fk_and_jacobian(chain, trial, trial_jacobian);
    const Error6 trial_e = pose_error(trial_tip, target);
    const double trial_cost = trial_e.squaredNorm();
    if (trial_cost < cost) {
      q = trial;
      e = trial_e;
      cost = trial_cost;
      std::swap(jacobian, trial_jacobian);
      lambda = std::max(lambda * 0.25, 1e-12);
    } else {
      lambda *= 8.0;
      if (lambda > 1e3) return false;  // stuck (at a limit, or in a local minimum)
    }
  }
  return converged(e, o);
}

struct SqpProblem {
  const SerialChain* chain;
  const Rigid* target;
  Jacobian jacobian;
};

double sqp_objective(unsigned n, const double* x, double* gradient, void* data) {
  auto& p = *static_cast<SqpProblem*>(data);
  const Q q = Eigen::Map<const Eigen::VectorXd>(x, n);
  const Rigid tip = fk_and_jacobian(*p.chain, q, p.jacobian);
  const Error6 e = pose_error(tip, *p.target);
  if (gradient != nullptr) {
    // Gauss–Newton: the error moves by J dq, so d(½|e|²)/dq ≈ −Jᵀe.
    Eigen::Map<Eigen::VectorXd>(gradient, n) = -(p.jacobian.transpose() * e);
  }
  return 0.5 * e.squaredNorm();
}

// SLSQP on ½|e|² within the joint limits, from q.
void sqp(const SerialChain& chain, const Rigid& target, Q& q, const IkOptions& o) {
  const auto n = static_cast<unsigned>(chain.dof());
  nlopt::opt opt(nlopt::LD_SLSQP, n);
  SqpProblem problem{&chain, &target, {}};
  opt.set_min_objective(sqp_objective, &problem);
  const JointVector lo = chain.lower(), hi = chain.upper();
  opt.set_lower_bounds(std::vector<double>(lo.data(), lo.data() + n));
  opt.set_upper_bounds(std::vector<double>(hi.data(), hi.data() + n));
  opt.set_stopval(0.25 * std::pow(std::min(o.position_tolerance_m, o.orientation_tolerance_rad), 2));
  opt.set_ftol_abs(1e-30);
  opt.set_maxeval(o.sqp_evaluations);
  std::vector<double> x(q.data(), q.data() + n);
  double value = 0.0;
  try {
    opt.optimize(x, value);
  } catch (const std::exception&) {
    // SLSQP gives up with a roundoff or a "more than maxeval" error: the
    // point it reached is still worth polishing.
  }
  q = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
  clamp_to_limits(chain, q);
}

bool distinct(const std::vector<JointVector>& found, const Q& q, double distinct_rad) {
  return std::all_of(found.begin(), found.end(),
                     [&](const JointVector& f) { return (f - q).cwiseAbs().maxCoeff() > distinct_rad; });
}

}  // namespace

JointVector SerialChain::lower() const {
  JointVector v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = joints[static_cast<std::size_t>(i)].lower;
  return v;
}

JointVector SerialChain::upper() const {
  JointVector v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = joints[static_cast<std::size_t>(i)].upper;
  return v;
}

Eigen::Isometry3d chain_fk(const SerialChain& chain, const JointVector& q) {
  return chain_frames(chain, q).back();
}

std::vector<Eigen::Isometry3d> chain_frames(const SerialChain& chain, const JointVector& q) {
  std::vector<Eigen::Isometry3d> frames;
  frames.reserve(chain.joints.size() + 1);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < chain.dof(); ++i) {
    const ChainJoint& joint = chain.joints[static_cast<std::size_t>(i)];
    t = t * joint.origin * joint_motion(joint, q[i]);
    frames.push_back(t);
  }
  frames.push_back(t * chain.tip);
  return frames;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> chain_jacobian(const SerialChain& chain, const JointVector& q) {
  if (chain.dof() > kMaxDof) throw std::invalid_argument("chain_jacobian: more than 8 joints");
  Jacobian jacobian;
  fk_and_jacobian(chain, q, jacobian);
  return jacobian;
}

IkSeedLibrary::IkSeedLibrary(const SerialChain& chain, int size, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double reach = chain.tip.translation().norm();
  for (const ChainJoint& j : chain.joints) reach += j.origin.translation().norm();
  // |p − p'|² + w·(3 − tr(RᵀR'))/2 = |Δp|² + w (1 − cos θ) ≈ |Δp|² + (w/2) θ²:
  // w/2 = (reach/10)² weighs a radian as a tenth of the reach.
  weight_ = 2.0 * std::pow(0.1 * reach, 2);
  for (int k = 0; k < size; ++k) {
    JointVector q(chain.dof());
    for (int i = 0; i < chain.dof(); ++i) {
      const ChainJoint& j = chain.joints[static_cast<std::size_t>(i)];
      // A revolute joint with a turn or more of range repeats its poses:
      // one turn of it, centred on zero where the limits allow, holds them all.
      double lo = j.lower, hi = j.upper;
      if (!j.prismatic && hi - lo >= 2.0 * M_PI) {
        lo = std::clamp(-M_PI, lo, hi - 2.0 * M_PI);
        hi = lo + 2.0 * M_PI;
      }
      q[i] = lo + unit(rng) * (hi - lo);
    }
    const Eigen::Isometry3d tip = chain_fk(chain, q);
    q_.push_back(q);
    position_.push_back(tip.translation());
    rotation_.push_back(tip.linear());
  }
}

std::vector<JointVector> IkSeedLibrary::nearest(const Eigen::Isometry3d& target, int count) const {
  const Eigen::Vector3d p = target.translation();
  const Eigen::Matrix3d r = target.linear();
  std::vector<std::pair<double, std::size_t>> scored(q_.size());
  for (std::size_t k = 0; k < q_.size(); ++k) {
    const double trace = r.col(0).dot(rotation_[k].col(0)) + r.col(1).dot(rotation_[k].col(1)) + r.col(2).dot(rotation_[k].col(2));
    scored[k] = {(position_[k] - p).squaredNorm() + 0.5 * weight_ * (3.0 - trace), k};
  }
  const std::size_t n = std::min(scored.size(), static_cast<std::size_t>(std::max(count, 0)));
  std::partial_sort(scored.begin(), scored.begin() + static_cast<std::ptrdiff_t>(n), scored.end());
  std::vector<JointVector> out;
  out.reserve(n);
  for (std::size_t k = 0; k < n; ++k) out.push_back(q_[scored[k].second]);
  return out;
}

IkResult solve_ik(const SerialChain& chain, const Eigen::Isometry3d& target, std::span<const JointVector> seeds,
                  const IkOptions& options) {
  IkResult result;
  if (chain.dof() > kMaxDof) throw std::invalid_argument("solve_ik: more than 8 joints");
  const Rigid goal(target);
  const JointVector lo = chain.lower(), hi = chain.upper();
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int stalls = 0;  // starts where damped least squares stalled
  for (int start = 0; start < options.max_starts; ++start) {
    if (static_cast<int>(result.solutions.size()) >= options.max_solutions) break;
    Q q(chain.dof());
    if (start < static_cast<int>(seeds.size())) {
      q = seeds[static_cast<std::size_t>(start)];
      clamp_to_limits(chain, q);
    } else {
      for (int i = 0; i < chain.dof(); ++i) q[i] = lo[i] + unit(rng) * (hi[i] - lo[i]);
    }
    ++result.starts;
    const Q from = q;
    bool by_sqp = false;
    bool ok = damped_least_squares(chain, goal, q, options, options.dls_iterations);
    if (!ok && ++stalls % std::max(options.sqp_after_stalls, 1) == 0) {
      q = from;
      sqp(chain, goal, q, options);
      ok = damped_least_squares(chain, goal, q, options, options.dls_iterations);
      by_sqp = true;
    }
    if (!ok || !distinct(result.solutions, q, options.distinct_rad)) continue;
    result.solutions.push_back(q);
    ++(by_sqp ? result.by_sqp : result.by_dls);
  }
  return result;
}

}  // namespace coverpath
