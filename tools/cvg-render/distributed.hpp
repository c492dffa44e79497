// cvg-render over MPI (built when CMake finds MPI): `mpirun -np N cvg-render scene.yaml -o out`.
#pragma once

#include <CLI/CLI.hpp>

#include "movie.hpp"
#include "render_options.hpp"

namespace pbvo::tools {

/// @brief Whether mpirun started this process (its environment says so): only then does
/// cvg-render initialise MPI, so that a plain run is the single-process tool.
bool launchedByMpirun();

/// @brief The distributed run: parses the command line on every rank, then loads each rank's
/// brick of the scene, renders it and composites the bricks on rank 0, which writes the image
/// and the stats (distributed.cpp); a movie's frames each so (--distribute image), or shared
/// out whole among the ranks (--distribute frames, the default for a movie:
/// distributed_frames.cpp). Returns the exit status of every rank: 0, or 2 after one message
/// for an error on any rank.
int distributedMain(CLI::App& app, int argc, char** argv, RenderOptions& o, FrameOptions& f);

class Ranks;

/// @brief A movie's frames shared out among the ranks, each rendering whole frames
/// (distributed_frames.cpp). Errors as distributedMain.
int runDistributedFrames(const RenderOptions& o, const FrameOptions& f, Ranks& ranks);

}  // namespace pbvo::tools
