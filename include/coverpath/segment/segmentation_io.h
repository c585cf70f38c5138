#pragma once
//! \file segmentation_io.h
//! The segmentation artifacts: segmentation.json and clusters.ply (docs/artifacts.md).

#include "coverpath/io/json.h"
#include "coverpath/segment/ccvt.h"

#include <filesystem>
#include <span>
#include <string>

namespace coverpath {

//! segmentation.json. `original_face` maps mesh faces to the file's faces (after
//! --repair some file faces have no cluster: they get -1); `num_file_faces` is
//! the file's triangle count. Pass an empty span when the mesh is the file.
Json segmentation_to_json(const Segmentation& seg, const CcvtOptions& options,
                          std::span<const std::int32_t> original_face = {}, std::int64_t num_file_faces = -1);

//! Reads a segmentation.json written for `mesh` (the same file, units and
//! repair), keeping its labels, generators and normals and recomputing areas,
//! face counts, parts and neighbours from the labels. Throws InputError naming
//! `path` when the file does not parse, does not match the mesh, or a
//! generator is not on its own face in its own cluster, or a normal is not a
//! direction.
Segmentation segmentation_from_json(const std::filesystem::path& path, const TriMesh& mesh,
                                    std::span<const std::int32_t> original_face = {},
                                    std::int64_t num_file_faces = -1);

//! clusters.ply: binary little-endian PLY of the mesh with per-face `red`,
//! `green`, `blue` (adjacent clusters never share a colour) and `cluster`.
std::string clusters_ply(const TriMesh& mesh, const Segmentation& seg);

//! A colour per cluster such that neighbours differ (greedy, largest degree first).
std::vector<std::array<std::uint8_t, 3>> cluster_colours(const Segmentation& seg);

}  // namespace coverpath
