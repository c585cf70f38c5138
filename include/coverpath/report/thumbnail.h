#pragma once
//! A small picture of a part, for lists of many parts (`coverpath batch`'s
//! index.html) and for file browsers: the mesh seen from the front right,
//! above (REP-103: x forward, y left, z up), orthographic, shaded by the
//! angle between each face and the view, on a transparent background.

#include "coverpath/core/tri_mesh.h"

#include <cstdint>
#include <span>
#include <string>

namespace coverpath {

struct ThumbnailOptions {
  //! Turns the part before it is drawn: the robot plan's first setup, so
  //! that the picture shows the part as it stands on its holder.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  int size_px = 160;     //!< width and height, in [16, 1024]
  int supersample = 3;   //!< samples per pixel along each axis (edges are smoothed), in [1, 4]
};

//! The part as a PNG file's bytes. Faces whose `marked` entry is non-zero are
//! drawn orange (the batch marks what the robot program does not clean);
//! `marked` is empty or has one entry per face. Throws Error (kInvalidOption)
//! for options out of range or a `marked` of the wrong length.
std::string render_thumbnail_png(const TriMesh& mesh, std::span<const std::uint8_t> marked = {},
                                 const ThumbnailOptions& options = {});

}  // namespace coverpath
