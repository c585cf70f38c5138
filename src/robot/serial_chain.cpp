// Kinematics of a serial chain: FK, the geometric Jacobian and numeric IK
// (damped least squares, with an SQP on the joint-limited problem when it
// stalls, over seeded and random starts). The chain comes from a URDF
// (urdf_chain.cpp); the UR closed form (kinematics.cpp) is its oracle in the
// tests, as KDL's FK is.
#include "coverpath/robot/serial_chain.h"

#include <nlopt.hpp>

#include <algorithm>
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

// The tip's error towards the target, in the base frame: position, then the
// rotation vector taking the tip's orientation to the target's.
using Error6 = Eigen::Matrix<double, 6, 1>;
Error6 pose_error(const Eigen::Isometry3d& tip, const Eigen::Isometry3d& target) {
  Error6 e;
  e.head<3>() = target.translation() - tip.translation();
  const Eigen::AngleAxisd turn(target.linear() * tip.linear().transpose());
  e.tail<3>() = turn.angle() * turn.axis();
  return e;
}

// FK and the Jacobian in one pass.
Eigen::Isometry3d fk_and_jacobian(const SerialChain& chain, const JointVector& q,
                                  Eigen::Matrix<double, 6, Eigen::Dynamic>& jacobian) {
  const int n = chain.dof();
  jacobian.resize(6, n);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> axes(static_cast<std::size_t>(n)), points(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const ChainJoint& joint = chain.joints[static_cast<std::size_t>(i)];
    t = t * joint.origin;
    axes[static_cast<std::size_t>(i)] = t.linear() * joint.axis;
    points[static_cast<std::size_t>(i)] = t.translation();
    t = t * joint_motion(joint, q[i]);
  }
  t = t * chain.tip;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& z = axes[static_cast<std::size_t>(i)];
    if (chain.joints[static_cast<std::size_t>(i)].prismatic) {
      jacobian.col(i) << z, Eigen::Vector3d::Zero();
    } else {
      jacobian.col(i) << z.cross(t.translation() - points[static_cast<std::size_t>(i)]), z;
    }
  }
  return t;
}

bool converged(const Error6& e, const IkOptions& o) {
  return e.head<3>().norm() <= o.position_tolerance_m && e.tail<3>().norm() <= o.orientation_tolerance_rad;
}

void clamp_to_limits(const SerialChain& chain, JointVector& q) {
  for (int i = 0; i < chain.dof(); ++i) {
    const ChainJoint& j = chain.joints[static_cast<std::size_t>(i)];
    q[i] = std::clamp(q[i], j.lower, j.upper);
  }
}

// Levenberg–Marquardt damped least squares from q, inside the limits.
// Returns whether it converged; q holds where it ended.
bool damped_least_squares(const SerialChain& chain, const Eigen::Isometry3d& target, JointVector& q,
                          const IkOptions& o, int iterations) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
  Eigen::Isometry3d tip = fk_and_jacobian(chain, q, jacobian);
  Error6 e = pose_error(tip, target);
  double cost = e.squaredNorm();
  double lambda = 1e-4;
  Eigen::Matrix<double, 6, Eigen::Dynamic> trial_jacobian;
  for (int it = 0; it < iterations; ++it) {
    if (converged(e, o)) return true;
    const Eigen::Matrix<double, 6, 6> jjt = jacobian * jacobian.transpose();
    const Eigen::Matrix<double, 6, 6> damped = jjt + lambda * Eigen::Matrix<double, 6, 6>::Identity();
    JointVector trial = q + jacobian.transpose() * damped.ldlt().solve(e);
    clamp_to_limits(chain, trial);
    const Eigen::Isometry3d trial_tip = fk_and_jacobian(chain, trial, trial_jacobian);
    const Error6 trial_e = pose_error(trial_tip, target);
    const double trial_cost = trial_e.squaredNorm();
    if (trial_cost < cost) {
      q = trial;
      e = trial_e;
      cost = trial_cost;
      jacobian.swap(trial_jacobian);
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
  const Eigen::Isometry3d* target;
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
};

double sqp_objective(unsigned n, const double* x, double* gradient, void* data) {
  auto& p = *static_cast<SqpProblem*>(data);
  const JointVector q = Eigen::Map<const JointVector>(x, n);
  const Eigen::Isometry3d tip = fk_and_jacobian(*p.chain, q, p.jacobian);
  const Error6 e = pose_error(tip, *p.target);
  if (gradient != nullptr) {
    // Gauss–Newton: the error moves by J dq, so d(½|e|²)/dq ≈ −Jᵀe.
    Eigen::Map<JointVector>(gradient, n) = -(p.jacobian.transpose() * e);
  }
  return 0.5 * e.squaredNorm();
}

// SLSQP on ½|e|² within the joint limits, from q.
void sqp(const SerialChain& chain, const Eigen::Isometry3d& target, JointVector& q, const IkOptions& o) {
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
  q = Eigen::Map<const JointVector>(x.data(), n);
  clamp_to_limits(chain, q);
}

bool distinct(const std::vector<JointVector>& found, const JointVector& q, double distinct_rad) {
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
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
  fk_and_jacobian(chain, q, jacobian);
  return jacobian;
}

IkResult solve_ik(const SerialChain& chain, const Eigen::Isometry3d& target, std::span<const JointVector> seeds,
                  const IkOptions& options) {
  IkResult result;
  const JointVector lo = chain.lower(), hi = chain.upper();
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int stalls = 0;  // starts where damped least squares stalled
  for (int start = 0; start < options.max_starts; ++start) {
    if (static_cast<int>(result.solutions.size()) >= options.max_solutions) break;
    JointVector q(chain.dof());
    if (start < static_cast<int>(seeds.size())) {
      q = seeds[static_cast<std::size_t>(start)];
      clamp_to_limits(chain, q);
    } else {
      for (int i = 0; i < chain.dof(); ++i) q[i] = lo[i] + unit(rng) * (hi[i] - lo[i]);
    }
    ++result.starts;
    const JointVector from = q;
    bool by_sqp = false;
    bool ok = damped_least_squares(chain, target, q, options, options.dls_iterations);
    if (!ok && ++stalls % std::max(options.sqp_after_stalls, 1) == 0) {
      q = from;
      sqp(chain, target, q, options);
      ok = damped_least_squares(chain, target, q, options, options.dls_iterations);
      by_sqp = true;
    }
    if (!ok || !distinct(result.solutions, q, options.distinct_rad)) continue;
    result.solutions.push_back(q);
    ++(by_sqp ? result.by_sqp : result.by_dls);
  }
  return result;
}

}  // namespace coverpath
