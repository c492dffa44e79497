/// @file scene_builder.hpp
/// @brief Building a CVG scene in code: the same objects, terms, camera and render settings as a
/// scene file (docs/scene-format.md), given as C++ values, with data from files or from memory.
///
/// Scene::load is a client of SceneBuilder: it reads the file into these calls (with each
/// value's line and column) and ends with build(), so a scene built in code and the same scene
/// from a file load, validate and render through one path. Every check a file's value gets, a
/// builder's value gets too, with the same message; errors are collected until build(), which
/// throws them together as an ErrorList. Messages name the object and the key ("object 'a': eta
/// must be in [0, 1], got 2"); a term's errors are located in it as "scene term:1:COL" or
/// "object 'ID' term:1:COL".
///
/// Relative data files are found as for a scene file in the current folder: there, in
/// dataPath(), SceneOptions::dataPaths and PBVO_DATA_PATH.
///
/// @code
///   pbvo::SceneBuilder b;
///   pbvo::PointObject bunny;
///   bunny.file = "data/bunny/bun_zipper.ply";
///   bunny.radius = pbvo::AttributeSource::constant(0.004);
///   b.points("bunny", bunny, {.opacity = pbvo::TransferFunction({{0, 0}, {1, 0.8}})});
///   b.procedural("ball", pbvo::ProceduralField::sphere(), {.bbox =
///   pbvo::Box3d{{-1,-1,-1},{1,1,1}}}); b.scene("union(bunny, ball)"); std::unique_ptr<pbvo::Scene>
///   scene = b.build();
/// @endcode
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pbvo/field/blend.hpp"
#include "pbvo/field/kernel.hpp"
#include "pbvo/core/math.hpp"
#include "pbvo/points/point_io.hpp"
#include "pbvo/points/point_set.hpp"
#include "pbvo/field/procedural.hpp"
#include "pbvo/scene/scene.hpp"
#include "pbvo/core/transfer.hpp"
#include "pbvo/core/transform.hpp"
#include "pbvo/volume/volume.hpp"

namespace pbvo {

/// @brief How a terminal object is coloured (the `color` key): a constant, a colour transfer
/// function of the object's value, the points' own colours, or the colours of one of the points'
/// properties (point files only; blended with the same kernel weights as the value, in the same
/// pass).
struct ColorSpec {
  enum class Kind { Constant, Transfer, PerPoint, Property };
  Kind kind = Kind::Constant;
  Rgbd constant{1, 1, 1};                         ///< Constant: each component in [0, 1]
  std::optional<ColorTransferFunction> transfer;  ///< Transfer
  ColorSource property;                           ///< Property: ColorSource::fromProperty(...)
};

/// @brief The keys every terminal object takes: `bbox` (where the object's data box goes in its
/// frame; unset: the normalised cube), `transform`, `opacity` (unset: identity) and `color`.
struct ObjectCommon {
  std::optional<Box3d> bbox;  ///< lo < hi on every axis
  std::optional<Affine3> transform;
  std::optional<TransferFunction> opacity;
  ColorSpec color;
};

/// @brief A `points` object: a point file or a PointSet in memory, and how its field is made.
struct PointObject {
  /// A point file (point_io.hpp); in a time series, with the frame number in it as `{frame}` or
  /// `{frame:0Nd}` (N digits, zero-padded; snap_{frame:03d}.hdf5); or empty and `files` or
  std::string file;
  /// A time series as a list: frame k loads files[k] (SceneOptions::frame); or empty and
  std::vector<std::string> files;
  std::shared_ptr<const PointSet> points;  ///< points in memory (then radius and value unset), or
  /// points in memory with named properties, mapped by radius, value and colour as a file's
  std::shared_ptr<const PointProperties> properties;
  AttributeSource radius, value;           ///< as PointLoadOptions
  std::string particles;  ///< HDF5 snapshots: PointLoadOptions::particleType (empty: PartType0)
  /// The smoothing-length convention (supportScale, kernel.hpp): h, 2h, gamma or a factor.
  std::string support = "auto";
  AttributeSource mass, density;  ///< sph blends: PointLoadOptions::mass and density
  bool periodic = false;             ///< PointLoadOptions::periodic
  std::optional<Box3d> periodicBox;  ///< PointLoadOptions::periodicBox
  Kernel kernel;
  Blend blend;
  std::string index = "auto";    ///< an index spec (influence.hpp), or auto
  std::optional<double> raster;  ///< pre-sample V on a grid of this edge (data units), > 0
  /// The field: `rbf` (kernels blended by Eq. (1)/(2), the default) or `delaunay` (barycentric on
  /// the Delaunay tetrahedralisation, delaunay.hpp; kernel, blend, index and raster do not apply).
  enum class Field { Rbf, Delaunay };
  Field field = Field::Rbf;
  std::optional<double> maxEdge;  ///< delaunay: DelaunayOptions::maxEdge, > 0; unset: auto
};

/// @brief A `volume` object: a volume file or a VolumeData in memory.
struct VolumeObject {
  /// A volume file (volume.hpp), `{frame}` in it for a time series (as PointObject::file), or
  /// empty and `files` (a time series as a list) or
  std::string file;
  std::vector<std::string> files;
  std::shared_ptr<const VolumeData> data;  ///< a volume in memory (then `load` is unused)
  VolumeLoadOptions load;                  ///< grid, raw layout, voxel size, non-finite voxels
  /// Where the voxels are: Voxels puts voxel (i, j, k) at (i, j, k)·voxel size (the world box
  /// [0, N-1]·voxel size); File at the file's own placement, VolumeData::fileFrame(), whose image
  /// of the index domain (its bounding box) is then the world box. bbox and transform compose on
  /// top of either.
  enum class Frame { Voxels, File };
  Frame frame = Frame::Voxels;
};

/// @brief Builds a Scene from objects given in code (see the file comment).
class SceneBuilder {
 public:
  explicit SceneBuilder(SceneOptions options = {});
  ~SceneBuilder();
  SceneBuilder(SceneBuilder&&) noexcept;
  SceneBuilder& operator=(SceneBuilder&&) noexcept;

  /// Folders searched for relative data files (a scene file's `data_path`).
  SceneBuilder& dataPath(std::vector<std::string> folders);
  /// A terminal object. `id` must be a valid object id (a letter or '_' first, then letters,
  /// digits, '_', '-', '.'; not an operator name) not defined before.
  SceneBuilder& points(const std::string& id, PointObject object, ObjectCommon common = {});
  SceneBuilder& volume(const std::string& id, VolumeObject object, ObjectCommon common = {});
  SceneBuilder& procedural(const std::string& id, ProceduralField field, ObjectCommon common = {});
  /// A cvg object: a CVG term over object ids (cvg.hpp), placed by `transform`.
  SceneBuilder& cvg(const std::string& id, const std::string& term,
                    std::optional<Affine3> transform = {});
  /// The root term (required).
  SceneBuilder& scene(const std::string& term);
  SceneBuilder& camera(const CameraSpec& camera);
  SceneBuilder& render(const RenderSpec& render);
  /// The camera of each frame of a movie (animation.hpp); checked as the file's section is.
  SceneBuilder& animation(const AnimationSpec& animation);

  /// Validates (references, cycles, nesting), finds and loads the reachable data, builds the
  /// graph. The builder can build again (each call loads anew).
  /// @throws ErrorList with every error collected, or Error.
  std::unique_ptr<Scene> build() const;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbvo
