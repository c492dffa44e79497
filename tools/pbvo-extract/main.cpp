// pbvo-extract: voxels near an iso-surface of a volume as a point set (Chen 2005 section 4.3).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "pbvo/core/error.hpp"
#include "pbvo/field/extract.hpp"
#include "pbvo/core/format.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/volume/volume.hpp"
#include "stats_json.hpp"
#include "tool_main.hpp"

namespace {

struct Options {
  std::string input, out, stats, iso, direction = "auto", radius = "auto", value = "raw";
  std::string epsilon = pbvo::formatDouble(pbvo::ExtractOptions{}.epsilonPercent) + "%";
  std::string grid, dims, type, endian = "little";
  std::uint64_t offset = 0;
  std::optional<double> voxelSize;
  std::string nonFinite = "refuse";
  bool world = false, fileFrame = false, quiet = false;
  int threads = 0;
};

int run(const Options& o) {
  const pbvo::tools::ThreadLimit threads(o.threads);
  const std::string ext = std::filesystem::path(o.out).extension().string();
  if (ext != ".vdb" && ext != ".ply")
    throw pbvo::Error(pbvo::FileLoc{o.out}, "the output must be .vdb (OpenVDB points) or .ply");

  pbvo::ExtractOptions e;
  std::tie(e.iso, e.isoPercent) = pbvo::parseNumberOrPercent(o.iso, "--iso");
  const auto [eps, epsPercent] = pbvo::parseNumberOrPercent(o.epsilon, "--epsilon");
  (void)epsPercent;  // ε is always a percentage of the value range; the % sign is optional
  e.epsilonPercent = eps;
  e.direction = pbvo::parseExtractDirection(o.direction, "--direction");
  if (o.radius != "auto") {
    double r = 0;
    if (!pbvo::parseDouble(o.radius, r) || !(r > 0))
      throw pbvo::Error("--radius must be a number of voxels > 0 or auto, got '" + o.radius + "'");
    e.radius = r;
  }
  if (o.value != "raw" && o.value != "normalized")
    throw pbvo::Error("--value must be raw or normalized");
  e.normalizedValue = o.value == "normalized";
  e.world = o.world;
  e.fileFrame = o.fileFrame;
  if (o.world && o.fileFrame) throw pbvo::Error("--world and --file-frame exclude each other");
  if (o.fileFrame && o.voxelSize)
    throw pbvo::Error("--voxel-size does not apply with --file-frame (the file places its voxels)");

  pbvo::VolumeLoadOptions load;
  load.grid = o.grid;
  if (o.nonFinite == "background")
    load.nonFinite = pbvo::NonFinite::Background;
  else if (o.nonFinite != "refuse")
    throw pbvo::Error("--non-finite must be refuse or background, got '" + o.nonFinite + "'");
  load.voxelSize =
      o.voxelSize
          ? std::optional<pbvo::Vec3d>(pbvo::Vec3d{*o.voxelSize, *o.voxelSize, *o.voxelSize})
          : std::nullopt;
  if (!o.dims.empty() || !o.type.empty()) {
    if (o.dims.empty() || o.type.empty())
      throw pbvo::Error("raw input needs both --dims and --type");
    pbvo::RawLayout raw;
    std::string d = o.dims;
    for (int a = 0; a < 3; ++a) {
      const auto comma = d.find(',');
      double v = 0;
      if ((a < 2) == (comma == std::string::npos) || !pbvo::parseDouble(d.substr(0, comma), v) ||
          v < 1 || v != std::floor(v))
        throw pbvo::Error("--dims must be NX,NY,NZ (positive integers), got '" + o.dims + "'");
      raw.dims[a] = static_cast<std::int64_t>(v);
      d = comma == std::string::npos ? "" : d.substr(comma + 1);
    }
    raw.type = pbvo::parseVoxelType(o.type);
    if (o.endian != "little" && o.endian != "big")
      throw pbvo::Error("--endian must be little or big");
    raw.bigEndian = o.endian == "big";
    raw.offset = o.offset;
    load.raw = raw;
  }

  auto t = pbvo::tools::Clock::now();
  const auto volume = pbvo::VolumeData::load(o.input, load);
  const double loadSeconds = pbvo::tools::secondsSince(t);
  const pbvo::ExtractResult r = pbvo::extractPoints(*volume, e);
  t = pbvo::tools::Clock::now();
  if (ext == ".vdb")
    pbvo::writePointSetVdb(o.out, r.points);
  else
    pbvo::writePointSetPly(o.out, r.points);
  const double writeSeconds = pbvo::tools::secondsSince(t);

  const bool above = r.direction == pbvo::ExtractOptions::Direction::Above;
  if (!o.quiet) {
    std::cerr << "pbvo-extract: values span [" << pbvo::formatDouble(volume->minValue()) << ", "
              << pbvo::formatDouble(volume->maxValue()) << "]; iso " << pbvo::formatDouble(r.tau)
              << ", epsilon " << pbvo::formatDouble(r.epsilon) << "\n";
    if (r.directionAutomatic)
      std::cerr << "pbvo-extract: direction " << (above ? "above" : "below")
                << " (the median of the boundary voxels, " << pbvo::formatDouble(r.boundaryMedian)
                << ", is " << (above ? "below" : "not below") << " the iso value)\n";
    std::cerr << "pbvo-extract: " << r.points.size() << " voxels in [" << pbvo::formatDouble(r.lo)
              << ", " << pbvo::formatDouble(r.hi) << "], radius "
              << pbvo::formatDouble(r.radiusVoxels) << " voxels"
              << (r.radiusAutomatic
                      ? " (max(4, 2 x spacing " + pbvo::formatDouble(r.spacingVoxels) + "))"
                      : "")
              << " -> " << o.out << " (" << r.seconds << " s)\n";
  }
  if (!o.stats.empty())
    pbvo::tools::writeStats(
        o.stats, "pbvo-extract",
        {{"inputs", {{"volume", o.input}}},
         {"outputs", {{"points", o.out}}},
         {"timings",
          {{"load_seconds", loadSeconds},
           {"extract_seconds", r.seconds},
           {"write_seconds", writeSeconds}}},
         {"work", {{"voxels_visited", r.voxelsVisited}, {"points_extracted", r.points.size()}}},
         {"index", pbvo::tools::indexSection({})},  // builds none: the same layout, empty
         {"volume",
          {{"dims", volume->dims()},
           {"voxel_size", {volume->voxelSize().x, volume->voxelSize().y, volume->voxelSize().z}},
           {"value_range", {volume->minValue(), volume->maxValue()}},
           {"non_finite_voxels", volume->nonFiniteVoxels()}}},
         {"extract",
          {{"iso", r.tau},
           {"epsilon", r.epsilon},
           {"epsilon_percent", e.epsilonPercent},
           {"direction", above ? "above" : "below"},
           {"direction_automatic", r.directionAutomatic},
           {"boundary_median", r.boundaryMedian},
           {"selected_range", {r.lo, r.hi}},
           {"radius_voxels", r.radiusVoxels},
           {"radius_automatic", r.radiusAutomatic},
           {"spacing_voxels", r.spacingVoxels}}}});
  return 0;
}

// The volume format registry, one line per format, for the help's footer.
std::string volumeFormatsHelp() {
  std::string text = "Volume formats:\n";
  for (const pbvo::VolumeFormat& f : pbvo::volumeFormats()) {
    std::string endings;
    for (const std::string& ending : f.endings)
      endings += (endings.empty() ? "" : ", ") + ending;
    text += "  " + f.name + " (" + (endings.empty() ? "--dims/--type" : endings) +
            "): " + f.synopsis + "\n";
  }
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "pbvo-extract: turn the voxels of a volume near an iso-surface into a point set (Chen 2005, "
      "section 4.3), written as an OpenVDB PointDataGrid (.vdb: P, pscale, value) or a PLY "
      "(x, y, z, radius, value)."};
  app.footer(
      "Example:\n"
      "  pbvo-extract data/cgal/images/skull_2.9.inr -o skull.vdb --iso 40% --epsilon 5% --radius "
      "auto\n"
      "Voxels in [iso, iso + eps] (above) or [iso - eps, iso] (below) are kept, eps a percentage "
      "of\n"
      "the value range. auto direction: above if the median of the boundary voxels is below iso.\n"
      "auto radius: max(4, 2 (V/N)^(1/3)) voxels for N points whose bounding box holds V voxels.\n"
      "Positions are voxel coordinates (with --world: times the voxel size; with --file-frame:\n"
      "the file's own placement, NIfTI sform/qform, INR origin, .vdb transform).\n" +
      volumeFormatsHelp() + "Exit status: 0 on success, 2 on bad options or input.");
  app.add_option("input", o.input,
                 "Volume: " + pbvo::volumeFileEndings() + ", or raw with --dims/--type")
      ->required();
  app.add_option("-o,--out", o.out, "Output .vdb or .ply")->required();
  app.add_option("--iso", o.iso, "Iso value: absolute, or a percentage of the value range (40%)")
      ->required();
  app.add_option("--epsilon", o.epsilon, "Margin as a percentage of the value range")
      ->capture_default_str();
  app.add_option("--direction", o.direction, "above | below | auto")->capture_default_str();
  app.add_option("--radius", o.radius, "Radius of influence in voxels, or auto")
      ->capture_default_str();
  app.add_option("--value", o.value, "raw | normalized (to [0, 1] over the value range)")
      ->capture_default_str();
  app.add_option("--grid", o.grid, "Grid name in a .vdb input");
  app.add_option("--dims", o.dims, "Raw input: NX,NY,NZ");
  app.add_option("--type", o.type,
                 "Raw input: uint8, int8, uint16, int16, uint32, int32, float32, float64");
  app.add_option("--endian", o.endian, "Raw input: little | big")->capture_default_str();
  app.add_option("--offset", o.offset, "Raw input: header bytes to skip")->capture_default_str();
  app.add_option("--voxel-size", o.voxelSize, "Override the voxel size")
      ->check(CLI::PositiveNumber);
  app.add_flag("--world", o.world, "Write world positions (voxel coordinates x voxel size)");
  app.add_flag("--file-frame", o.fileFrame,
               "Write positions at the file's own placement (NIfTI sform/qform, INR VX/VY/VZ and "
               "TX/TY/TZ, the .vdb grid's transform), as a scene's frame: file places the volume");
  app.add_option("--non-finite", o.nonFinite,
                 "refuse (default) | background: NaN and inf voxels become background")
      ->capture_default_str();
  pbvo::tools::addStatsOption(app, o.stats);
  pbvo::tools::addThreadsOption(app, o.threads);
  app.add_flag("--quiet", o.quiet, "No summary on stderr");
  return pbvo::tools::toolMain("pbvo-extract", app, argc, argv, [&] { return run(o); });
}
