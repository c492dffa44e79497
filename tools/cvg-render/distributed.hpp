// cvg-render over MPI (built when CMake finds MPI): `mpirun -np N cvg-render scene.yaml -o out`.
#pragma once

#include <CLI/CLI.hpp>

#include "render_options.hpp"

namespace pbvo::tools {

/// @brief Whether mpirun started this process (its environment says so): only then does
/// cvg-render initialise MPI, so that a plain run is the single-process tool.
bool launchedByMpirun();

/// @brief The distributed run: parses the command line on every rank, then loads each rank's
/// brick of the scene, renders it and composites the bricks on rank 0, which writes the image
/// and the stats (distributed.cpp). Returns the exit status of every rank: 0, or 2 after one
/// message for an error on any rank.
int distributedMain(CLI::App& app, int argc, char** argv, RenderOptions& o);

}  // namespace pbvo::tools
