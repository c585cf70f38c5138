#include "coverpath/view/candidate_rays.h"

#include "coverpath/core/exceptions.h"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace coverpath {
namespace {

struct Problem {
  double R = 0, l = 0, rho = 0;  // sphere radius, spacing, cap radius in the tangent plane
  std::int32_t n = 0;            // points, c_1 included (fixed at the pole)
  // Spacing constraints are kept only for pairs that can come close (SLSQP is
  // dense in the constraints); the solution is checked against all pairs.
  std::vector<std::pair<std::int32_t, std::int32_t>> pairs;
};

// Points of a hexagonal lattice of spacing h within radius rho, nearest first
// (ties by angle), the origin first.
std::vector<Eigen::Vector2d> hex_lattice(double h, double rho) {
  std::vector<Eigen::Vector2d> pts;
  const int reach = static_cast<int>(std::ceil(rho / h)) + 2;
  for (int b = -reach; b <= reach; ++b)
    for (int a = -reach; a <= reach; ++a) {
      const Eigen::Vector2d p(h * (a + 0.5 * b), h * (std::sqrt(3.0) / 2.0) * b);
      if (p.norm() <= rho * (1.0 - 1e-12)) pts.push_back(p);
    }
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    const double a = p.squaredNorm(), b = q.squaredNorm();
    if (std::abs(a - b) > 1e-18) return a < b;
    return std::atan2(p.y(), p.x()) < std::atan2(q.y(), q.x());
  });
  return pts;
}

Eigen::Vector3d lift(const Problem& P, double x, double y) {
  return {x, y, std::sqrt(std::max(0.0, P.R * P.R - x * x - y * y))};
}

// Worst violation of the spacing (13) and cap (12) constraints, in metres.
double violation(const Problem& P, const std::vector<Eigen::Vector3d>& c) {
  double worst = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    worst = std::max(worst, (P.R * std::cos(std::asin(std::min(1.0, P.rho / P.R)))) - c[i].z());
    for (std::size_t j = i + 1; j < c.size(); ++j) worst = std::max(worst, P.l - (c[i] - c[j]).norm());
  }
  return worst;
}

// SLSQP on the free points (all but c_1); returns the centres and NLopt's code.
std::vector<Eigen::Vector3d> solve(const Problem& P, const std::vector<Eigen::Vector2d>& start, int& code,
                                   double& objective) {
  const std::int32_t free = P.n - 1;
  std::vector<double> x(2 * static_cast<std::size_t>(free));
  for (std::int32_t k = 0; k < free; ++k) {
    x[2 * k] = start[k + 1].x();
    x[2 * k + 1] = start[k + 1].y();
  }
  if (free > 0) {
    nlopt::opt opt(nlopt::LD_SLSQP, static_cast<unsigned>(x.size()));
    opt.set_min_objective(
        [](unsigned n, const double* v, double* grad, void*) {
          double f = 0.0;
          for (unsigned i = 0; i < n; ++i) {
            f += v[i] * v[i];  // eq. 10
            if (grad) grad[i] = 2.0 * v[i];
          }
          return f;
        },
        nullptr);
    const std::size_t m = static_cast<std::size_t>(free) + P.pairs.size();
    // Constraints g <= 0, scaled by 1/l² so the tolerance is relative.
    opt.add_inequality_mconstraint(
        [](unsigned mm, double* result, unsigned n, const double* v, double* grad, void* data) {
          const Problem& P = *static_cast<const Problem*>(data);
          const std::int32_t free = static_cast<std::int32_t>(n / 2);
          if (grad) std::fill(grad, grad + static_cast<std::size_t>(mm) * n, 0.0);
          const double s = 1.0 / (P.l * P.l);
          auto xy = [&](std::int32_t i, double& xi, double& yi) {
            xi = i == 0 ? 0.0 : v[2 * (i - 1)];
            yi = i == 0 ? 0.0 : v[2 * (i - 1) + 1];
          };
          unsigned r = 0;
          for (std::int32_t k = 1; k <= free; ++k, ++r) {  // eq. 12: x² + y² <= rho²
            double xk, yk;
            xy(k, xk, yk);
            result[r] = s * (xk * xk + yk * yk - P.rho * P.rho);
            if (grad) {
              grad[r * n + 2 * (k - 1)] = s * 2.0 * xk;
              grad[r * n + 2 * (k - 1) + 1] = s * 2.0 * yk;
            }
          }
          for (const auto& [i, j] : P.pairs) {  // eq. 13: |c_i - c_j|² >= l²
            {
              double xi, yi, xj, yj;
              xy(i, xi, yi);
              xy(j, xj, yj);
              const double zi = std::sqrt(std::max(1e-30, P.R * P.R - xi * xi - yi * yi));
              const double zj = std::sqrt(std::max(1e-30, P.R * P.R - xj * xj - yj * yj));
              const double dx = xi - xj, dy = yi - yj, dz = zi - zj;
              result[r] = s * (P.l * P.l - (dx * dx + dy * dy + dz * dz));
              if (grad) {
                if (i > 0) {
                  grad[r * n + 2 * (i - 1)] = -s * (2.0 * dx - 2.0 * dz * xi / zi);
                  grad[r * n + 2 * (i - 1) + 1] = -s * (2.0 * dy - 2.0 * dz * yi / zi);
                }
                grad[r * n + 2 * (j - 1)] = -s * (-2.0 * dx + 2.0 * dz * xj / zj);
                grad[r * n + 2 * (j - 1) + 1] = -s * (-2.0 * dy + 2.0 * dz * yj / zj);
              }
              ++r;
            }
          }
        },
        const_cast<Problem*>(&P), std::vector<double>(m, 1e-12));
    opt.set_xtol_rel(1e-10);
    opt.set_ftol_rel(1e-14);
    opt.set_maxeval(200);
    try {
      code = static_cast<int>(opt.optimize(x, objective));
    } catch (const std::exception&) {
      code = -1;  // roundoff or a failed line search: keep the last point
    }
  }
  std::vector<Eigen::Vector3d> c{{0.0, 0.0, P.R}};
  objective = 0.0;
  for (std::int32_t k = 0; k < free; ++k) {
    c.push_back(lift(P, x[2 * k], x[2 * k + 1]));
    objective += x[2 * k] * x[2 * k] + x[2 * k + 1] * x[2 * k + 1];
  }
  return c;
}

// A start with n points: the hex lattice of spacing l if it holds n, else a
// tighter lattice (infeasible; the solver must spread it out).
std::vector<Eigen::Vector2d> start_for(const Problem& P, std::int32_t n) {
  double h = P.l * (1.0 + 1e-6);
  auto pts = hex_lattice(h, P.rho);
  while (static_cast<std::int32_t>(pts.size()) < n && h > 1e-6 * P.l) {
    h *= 0.97;
    pts = hex_lattice(h, P.rho);
  }
  pts.resize(std::min<std::size_t>(pts.size(), static_cast<std::size_t>(n)));
  return pts;
}

}  // namespace

CandidateRays candidate_rays(const CandidateRayOptions& o) {
  if (!(o.standoff_m > 0) || !(o.nozzle_radius_m > 0)) {
    throw OptionError("candidate rays: standoff and nozzle radius must be positive");
  }
  if (!(o.cap_angle_rad > 0) || !(o.cap_angle_rad < M_PI / 2)) {
    throw OptionError("candidate rays: the cap angle phi must lie in (0, pi/2) rad");
  }
  if (o.count < 0) throw OptionError("candidate rays: the count must be positive (0: as many as fit)");
  Problem P;
  P.R = o.standoff_m;
  P.l = 2.0 * o.nozzle_radius_m * std::cos(std::atan(o.nozzle_radius_m / o.standoff_m));  // eq. 14
  P.rho = P.R * std::sin(o.cap_angle_rad);
  const double tolerance = 1e-9 * P.R;

  auto attempt = [&](std::int32_t n, CandidateRays& out) {
    P.n = n;
    const auto start = start_for(P, n);
    if (static_cast<std::int32_t>(start.size()) < n) return false;
    out.start_objective_m2 = 0.0;
    for (const auto& p : start) out.start_objective_m2 += p.squaredNorm();
    // Pairs near each other at the start; any pair the solution brings close
    // joins the set and the problem is solved again.
    P.pairs.clear();
    for (std::int32_t i = 0; i < n; ++i)
      for (std::int32_t j = i + 1; j < n; ++j)
        if ((start[i] - start[j]).norm() < 2.0 * P.l) P.pairs.emplace_back(i, j);
    for (int round = 0; round < 4; ++round) {
      double objective = 0.0;
      out.centres = solve(P, start, out.nlopt_result, objective);
      out.objective_m2 = objective;
      bool added = false;
      for (std::int32_t i = 0; i < n; ++i)
        for (std::int32_t j = i + 1; j < n; ++j) {
          if ((out.centres[i] - out.centres[j]).norm() >= 1.2 * P.l) continue;
          if (std::find(P.pairs.begin(), P.pairs.end(), std::pair{i, j}) != P.pairs.end()) continue;
          P.pairs.emplace_back(i, j);
          added = true;
        }
      if (!added) break;
    }
    out.max_violation_m = violation(P, out.centres);
    return out.max_violation_m <= tolerance;
  };

  // Packing bound: discs of diameter l in the cap (widened by l/2) cover at
  // most the hexagonal density; more cannot fit, whatever the optimiser does.
  const double most = 0.9069 * std::pow(P.rho + 0.5 * P.l, 2) / std::pow(0.5 * P.l, 2);
  CandidateRays best;
  if (o.count > most) {
    throw OptionError("candidate rays: " + std::to_string(o.count) + " rays of spacing " + std::to_string(P.l) +
                      " m cannot fit in a cap of " + std::to_string(o.cap_angle_rad) + " rad (at most about " +
                      std::to_string(static_cast<int>(most)) + "); use fewer or a wider cap");
  }
  if (o.count > 0) {
    if (!attempt(o.count, best)) {
      throw OptionError("candidate rays: " + std::to_string(o.count) + " rays of spacing " +
                        std::to_string(P.l) + " m do not fit in a cap of " + std::to_string(o.cap_angle_rad) +
                        " rad; use fewer or a wider cap");
    }
  } else {
    // The hexagonal lattice's count is always feasible but not always the
    // largest. Try the packing bound first (if it is feasible, nothing larger
    // can be), else bisect between the lattice count and the bound.
    auto n = static_cast<std::int32_t>(hex_lattice(P.l * (1.0 + 1e-6), P.rho).size());
    std::int32_t hi = std::max(n, static_cast<std::int32_t>(most));
    if (hi == n || !attempt(hi, best)) {
      if (!attempt(n, best)) {
        throw Error(ErrorKind::kInternal, "candidate rays: the lattice start itself is infeasible");
      }
      CandidateRays denser;
      while (hi - n > 1) {
        const std::int32_t mid = n + (hi - n) / 2;
        if (attempt(mid, denser)) {
          best = std::move(denser);
          n = mid;
        } else {
          hi = mid;
        }
      }
    }
  }
  best.spacing_m = P.l;
  best.lattice_count = static_cast<std::int32_t>(hex_lattice(P.l * (1.0 + 1e-6), P.rho).size());
  // The paper's order: by distance to c_1 (c_1 itself first).
  std::stable_sort(best.centres.begin() + 1, best.centres.end(), [&](const auto& a, const auto& b) {
    return (a - best.centres[0]).norm() < (b - best.centres[0]).norm();
  });
  for (const auto& c : best.centres) best.directions.push_back(c / P.R);
  return best;
}

}  // namespace coverpath
