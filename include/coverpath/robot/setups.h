#pragma once
//! \file setups.h
//! Several setups of the part: the poses it can rest in, the candidates
//! `setups: auto` weighs, the fewest of them that reach every viewpoint, and
//! the operator's instruction between two setups.

#include "coverpath/core/tri_mesh.h"
#include "coverpath/robot/cell.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace coverpath {

//! The centre of mass: of the enclosed volume for a closed part, else of the
//! surface (a shell of even thickness).
Eigen::Vector3d centre_of_mass(const TriMesh& part, bool closed);

//! A pose the part rests in on a flat support: a facet of its convex hull
//! (coplanar hull triangles together) that holds the centre of mass above it.
struct RestingPose {
  Eigen::Vector3d down_normal = -Eigen::Vector3d::UnitZ();  //!< the facet's outward normal, part frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   //!< part frame → cell, turning down_normal to −z
  //! The least tilt that tips it over: atan(distance from the centre of
  //! mass's foot to the nearest facet edge / the centre of mass's height).
  double tipping_angle_rad = 0.0;
  double support_area_m2 = 0.0;  //!< the facet's area
};

//! Every resting pose, the most stable (largest tipping angle) first. Empty
//! for a part that spans no volume.
std::vector<RestingPose> resting_poses(const TriMesh& part, bool closed);

//! Roll, pitch, yaw (about fixed x, y, z: R = Rz·Ry·Rx) of a rotation.
Eigen::Vector3d rpy_of(const Eigen::Matrix3d& rotation);

//! `setups: auto`'s candidates: the cell's own placement first, then the
//! `search.resting_poses` most stable resting poses, each turned
//! `search.turns` times about the vertical.
std::vector<Setup> setup_candidates(const TriMesh& part, bool closed, const Cell& cell);

//! The fewest candidates that together reach every viewpoint any of them
//! reaches (at most `max_setups`; with fewer, those that reach the most).
//! `angle[c][v]`: the ray correction of viewpoint v in candidate c, < 0 when
//! c does not reach v. Among covers of the same size, the smallest summed
//! correction wins (each viewpoint counted in the candidate where it is
//! least corrected), then the earliest candidates. Exact while the
//! combinations to weigh stay few, greedy beyond. Returns indices, ascending.
std::vector<std::int32_t> choose_setups(const std::vector<std::vector<double>>& angle, int max_setups);

//! What the operator does to go from the previous setup's part pose to
//! this one (`previous` null: from the part as its file has it), in words.
std::string setup_instruction(std::size_t index, const Setup& setup, const Eigen::Isometry3d& pose,
                              const Eigen::Isometry3d* previous);

}  // namespace coverpath
