#pragma once
// The mesh-input options every subcommand that reads a part shares.

#include "coverpath/io/read_mesh.h"

#include <CLI/CLI.hpp>

#include <string>

namespace coverpath::cli {

struct MeshInput {
  std::string path;
  std::string units = "auto";
  bool repair = false;

  void add_to(CLI::App& command) {
    command.add_option("MESH", path, "Triangle mesh: .stl .ply .obj .off .3mf")->required();
    command.add_option("--units", units, "Units of the file: m, mm, cm, in or auto (diagonal > 2 means mm)")
        ->check(CLI::IsMember(unit_names()))
        ->default_val("auto");
    command.add_flag("--repair", repair,
                     "Drop unreferenced vertices, degenerate and duplicate faces (listed in the output)");
  }
  ReadOptions read_options() const { return {.units = parse_units(units), .repair = repair}; }
};

}  // namespace coverpath::cli
