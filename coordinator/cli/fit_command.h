#pragma once
#include <CLI/CLI.hpp>

namespace trajlut::cli {

// `trajlut fit ROBOT.urdf`: the primitives fitted to the URDF's collision
// meshes, written for inspection, with fitted volume against the mesh's.
void add_fit_command(CLI::App& app);

}  // namespace trajlut::cli
