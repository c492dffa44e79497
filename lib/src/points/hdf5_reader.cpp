// Particle snapshots in HDF5 (.hdf5, .h5) in the Gadget/SWIFT layout, through libhdf5's C API:
// the `Header` group's attributes (NumFilesPerSnapshot, MassTable) and a group per particle
// type, PartType0..PartType5, each with a `Coordinates` dataset of N x 3 and any others of N or
// N x k rows. Coordinates are read as doubles whatever their stored type (a far-from-origin box
// in float64 keeps its precision); every other numeric dataset becomes properties: one of N rows
// by its name ("Density"), one of N x 3 by component ("Velocities.x", ".y", ".z"), one of N x k
// otherwise by index ("Name.0", ...). Without a `Masses` dataset a non-zero MassTable entry for
// the type is the property `Masses` (Gadget writes equal masses there). A snapshot in several
// files (snap_042.0.hdf5 ... snap_042.N-1.hdf5, NumFilesPerSnapshot = N) is read whole from any
// of its files. The datasets' shapes give the particle counts; a header that counts more
// (NumPart_ThisFile, NumPart_Total) is refused, as is a dataset whose values the file does not
// store. Errors name the file and the dataset.
#include <hdf5.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <regex>
#include <string_view>
#include <vector>

#include "core/huge_pages.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "points/point_table.hpp"

namespace pbvo::detail {

namespace {

// An HDF5 identifier closed by its own close function when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// libhdf5 (Debian's serial build) is not thread-safe, and prints its error stack to stderr
// unless told not to: every call goes through this lock, with the printing off.
std::mutex& hdf5Mutex() {
  static std::mutex m;
  static const bool quiet = [] { return H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0; }();
  (void)quiet;
  return m;
}

// What libhdf5 said about the call that failed last: its innermost error ("truncated file: eof =
// ..." for a file cut short, "file signature not found" for one that is not HDF5, "required
// filter 'lzf' is not registered"), as " (libhdf5: ...)", or "" when it said nothing.
std::string libhdf5Reason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
        // Not the plugin search's (a filter not found is the frame above it).
        const bool plugins = e->func_name && std::string_view(e->func_name).substr(0, 4) == "H5PL";
        if (e->desc && *e->desc && !plugins) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &reason);
  return reason.empty() ? reason : " (libhdf5: " + reason + ")";
}

bool hasLink(hid_t where, const std::string& name) {
  return H5Lexists(where, name.c_str(), H5P_DEFAULT) > 0;
}

// A numeric attribute of `group` as doubles (empty when absent or not numeric).
std::vector<double> attribute(hid_t group, const char* name) {
  if (H5Aexists(group, name) <= 0) return {};
  const Handle a(H5Aopen(group, name, H5P_DEFAULT), H5Aclose);
  const Handle type(H5Aget_type(a.get()), H5Tclose);
  const H5T_class_t c = H5Tget_class(type.get());
  if (c != H5T_INTEGER && c != H5T_FLOAT) return {};
  const Handle space(H5Aget_space(a.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n <= 0 || n > 64) return {};
  std::vector<double> v(static_cast<std::size_t>(n));
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()) < 0) return {};
  return v;
}

// A string attribute of `group` (fixed or variable length; empty when absent or not a string).
std::string textAttribute(hid_t group, const char* name) {
  if (H5Aexists(group, name) <= 0) return {};
  const Handle a(H5Aopen(group, name, H5P_DEFAULT), H5Aclose);
  const Handle type(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) return {};
  const Handle space(H5Aget_space(a.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) return {};
  const Handle memory(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_cset(memory.get(), H5Tget_cset(type.get()));  // h5py writes UTF-8, SWIFT ASCII
  if (H5Tis_variable_str(type.get()) > 0) {
    H5Tset_size(memory.get(), H5T_VARIABLE);
    char* text = nullptr;
    if (H5Aread(a.get(), memory.get(), &text) < 0 || !text) return {};
    std::string s(text);
    H5free_memory(text);
    return s;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > 4096) return {};
  std::string s(size + 1, '\0');
  H5Tset_size(memory.get(), size + 1);
  if (H5Aread(a.get(), memory.get(), s.data()) < 0) return {};
  return s.substr(0, s.find('\0'));
}

// Every numeric or string attribute of `group` as text ("a, b, c" for arrays), named prefix +
// its name, in the order of the names.
PointMetadata attributesOf(hid_t group, const std::string& prefix) {
  PointMetadata out;
  H5O_info_t info;
  if (H5Oget_info2(group, &info, H5O_INFO_NUM_ATTRS) < 0) return out;
  for (hsize_t k = 0; k < info.num_attrs && k < 256; ++k) {
    char name[256];
    if (H5Aget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name,
                           H5P_DEFAULT) < 0)
      continue;
    std::string text = textAttribute(group, name);
    if (text.empty()) {
      const std::vector<double> v = attribute(group, name);
      for (std::size_t i = 0; i < v.size(); ++i)
        text += (i ? ", " : "") + formatDouble(v[i]);
    }
    if (!text.empty()) out.emplace_back(prefix + name, text);
  }
  return out;
}

// The particles of type k that the Header attribute `name` counts (with `name`_HighWord, where
// Gadget keeps the upper 32 bits of NumPart_Total), or -1 when it counts none.
double headerCount(hid_t file, const std::string& name, int k) {
  if (!hasLink(file, "Header")) return -1;
  const Handle header(H5Gopen2(file, "Header", H5P_DEFAULT), H5Gclose);
  const std::vector<double> low = attribute(header.get(), name.c_str());
  const std::vector<double> high = attribute(header.get(), (name + "_HighWord").c_str());
  if (k < 0 || k >= static_cast<int>(low.size())) return -1;
  const auto at = static_cast<std::size_t>(k);
  return low[at] + (at < high.size() ? high[at] * 4294967296.0 : 0.0);
}

// A header that counts more particles of `type` than the file (or snapshot) holds: a file cut
// short or a count gone wrong, refused rather than read as fewer particles. A header counting
// fewer is let be (a group added to a file after its header was written).
void checkCount(const std::string& path, const std::string& attribute, double counted,
                const std::string& type, std::size_t rows, const std::string& where) {
  if (counted > static_cast<double>(rows))
    throw Error(FileLoc{path}, "Header/" + attribute + " counts " + formatDouble(counted) +
                                   " particles of " + type + " but dataset '" + type +
                                   "/Coordinates' has " + std::to_string(rows) + " rows" + where);
}

// The files of the snapshot `path` belongs to: itself, or all N of a multi-file snapshot.
std::vector<std::string> snapshotFiles(const std::string& path, hid_t file) {
  std::vector<double> files;
  if (hasLink(file, "Header")) {
    const Handle header(H5Gopen2(file, "Header", H5P_DEFAULT), H5Gclose);
    files = attribute(header.get(), "NumFilesPerSnapshot");
  }
  const double n = files.empty() ? 1 : files[0];
  if (!(n >= 1 && n <= 65536 && n == std::floor(n)))
    throw Error(FileLoc{path}, "Header/NumFilesPerSnapshot is " + formatDouble(n) +
                                   ": expected a whole number from 1 to 65536");
  if (n == 1) return {path};
  static const std::regex indexed(R"((.*)\.(\d+)\.(hdf5|h5))");
  std::smatch m;
  if (!std::regex_match(path, m, indexed))
    throw Error(FileLoc{path}, "Header/NumFilesPerSnapshot is " + std::to_string(int(n)) +
                                   " but the file name has no index (NAME.K.hdf5)");
  std::vector<std::string> all;
  for (int k = 0; k < static_cast<int>(n); ++k)
    all.push_back(m[1].str() + "." + std::to_string(k) + "." + m[3].str());
  return all;
}

// The rows and columns of a numeric dataset of rank 1 or 2, or {0, 0} for one to skip.
std::pair<hsize_t, hsize_t> shapeOf(hid_t dataset) {
  const Handle type(H5Dget_type(dataset), H5Tclose);
  const H5T_class_t c = H5Tget_class(type.get());
  if (c != H5T_INTEGER && c != H5T_FLOAT) return {0, 0};
  const Handle space(H5Dget_space(dataset), H5Sclose);
  hsize_t dims[2] = {0, 0};
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2) return {0, 0};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  return {dims[0], rank == 2 ? dims[1] : 1};
}

// Whether the file stores every value of a dataset. One can declare rows its file never stored
// (a writer that stopped early, or a hostile file: 2^28 rows in a few kilobytes), which libhdf5
// reads as the fill value: gigabytes of zeros taken for particles. libhdf5 1.10's space status
// calls every compressed dataset partly allocated, so chunks are counted instead.
bool storedWhole(hid_t dataset) {
  const Handle plist(H5Dget_create_plist(dataset), H5Pclose);
  if (H5Pget_layout(plist.get()) != H5D_CHUNKED) {
    H5D_space_status_t status = H5D_SPACE_STATUS_ERROR;
    return H5Dget_space_status(dataset, &status) >= 0 && status == H5D_SPACE_STATUS_ALLOCATED;
  }
  const Handle space(H5Dget_space(dataset), H5Sclose);
  hsize_t dims[2] = {0, 0}, chunk[2] = {0, 0};  // rank 1 or 2 (shapeOf)
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2 || H5Sget_simple_extent_dims(space.get(), dims, nullptr) != rank ||
      H5Pget_chunk(plist.get(), rank, chunk) != rank)
    return false;
  hsize_t chunks = 1;
  for (int k = 0; k < rank; ++k) {
    if (chunk[k] == 0) return false;
    chunks *= (dims[k] + chunk[k] - 1) / chunk[k];  // dims below 2^32 x 64 (readAll)
  }
  hsize_t written = 0;
  return H5Dget_num_chunks(dataset, space.get(), &written) >= 0 && written == chunks;
}

// Every value of a dataset of rows x columns as doubles into `out` (libhdf5 converts the stored
// type); `allocate(count)` gives the room and returns where it starts.
// Refuses a dataset too large for pbvo, or whose values the file does not all store.
void checkReadable(const std::string& file, const std::string& name, hid_t dataset, hsize_t rows,
                   hsize_t columns) {
  if (rows > (hsize_t{1} << 32) || columns > 64)
    throw Error(FileLoc{file}, "dataset '" + name + "': " + std::to_string(rows) + " x " +
                                   std::to_string(columns) + " is more than pbvo reads");
  if (rows * columns > 0 && !storedWhole(dataset))
    throw Error(FileLoc{file}, "dataset '" + name + "': its " + std::to_string(rows) + " x " +
                                   std::to_string(columns) +
                                   " values are not all stored in the file (never written)");
}

template <class Allocate>
void readInto(const std::string& file, const std::string& name, hid_t dataset, hsize_t rows,
              hsize_t columns, const Allocate& allocate) {
  checkReadable(file, name, dataset, rows, columns);
  double* out = nullptr;
  try {
    out = allocate(static_cast<std::size_t>(rows * columns));
  } catch (const std::bad_alloc&) {
    throw Error(FileLoc{file}, "dataset '" + name + "': no memory for its " +
                                   std::to_string(rows) + " rows");
  }
  if (rows * columns > 0 && H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    const std::string reason = libhdf5Reason();
    throw Error(FileLoc{file}, "dataset '" + name + "': cannot be read" +
                                   (reason.empty() ? " (truncated or corrupt)" : reason));
  }
}

std::vector<double> readAll(const std::string& file, const std::string& name, hid_t dataset,
                            hsize_t rows, hsize_t columns) {
  std::vector<double> v;
  readInto(file, name, dataset, rows, columns, [&](std::size_t n) {
    v.resize(n);
    return v.data();
  });
  return v;
}

// Thrown while a snapshot is read in place (Hdf5Selection::inPlace) at a dataset the load reads
// that is not stored plainly: the snapshot is then read through libhdf5.
struct NotPlain {};

// Column `column` of a dataset of rows x columns stored plainly (FileColumn): contiguous, within
// the file, little-endian IEEE float32 or float64 on a little-endian host; else NotPlain.
FileColumn plainColumn(const std::string& path, hid_t dataset, hsize_t rows, hsize_t columns,
                       hsize_t column) {
  if constexpr (std::endian::native != std::endian::little) throw NotPlain{};
  const Handle plist(H5Dget_create_plist(dataset), H5Pclose);
  const Handle type(H5Dget_type(dataset), H5Tclose);
  if (H5Pget_layout(plist.get()) != H5D_CONTIGUOUS || H5Pget_external_count(plist.get()) != 0)
    throw NotPlain{};
  const bool f32 = H5Tequal(type.get(), H5T_IEEE_F32LE) > 0;
  if (!f32 && !(H5Tequal(type.get(), H5T_IEEE_F64LE) > 0)) throw NotPlain{};
  const std::uint32_t size = f32 ? 4 : 8;
  const hsize_t bytes = rows * columns * size;  // rows < 2^32 + 1, columns <= 64 (checkReadable)
  const haddr_t offset = H5Dget_offset(dataset);
  std::error_code ec;
  const std::uintmax_t fileSize = std::filesystem::file_size(path, ec);
  if (offset == HADDR_UNDEF || ec || H5Dget_storage_size(dataset) != bytes ||
      offset > fileSize || bytes > fileSize - offset)
    throw NotPlain{};
  return {offset, size, static_cast<std::uint32_t>(columns), static_cast<std::uint32_t>(column), 0};
}

// The names of the links (datasets) of a group, in the file's order.
std::vector<std::string> linkNames(hid_t group) {
  std::vector<std::string> names;
  H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
        static_cast<std::vector<std::string>*>(out)->push_back(name);
        return 0;
      },
      &names);
  return names;
}

std::string columnName(const std::string& dataset, hsize_t column, hsize_t columns) {
  if (columns == 1) return dataset;
  if (columns == 3) return dataset + "." + "xyz"[column];
  return dataset + "." + std::to_string(column);
}

// Whether a file of a multi-file snapshot holds no particles of `type` and says so: its header
// counts none, and it has no group for them or an empty Coordinates (Gadget writes files whose
// share of a type is empty either way).
bool emptyShare(hid_t file, const std::string& type) {
  if (headerCount(file, "NumPart_ThisFile", type[8] - '0') != 0) return false;
  if (!hasLink(file, type)) return true;
  const Handle group(H5Gopen2(file, type.c_str(), H5P_DEFAULT), H5Gclose);
  if (!hasLink(group.get(), "Coordinates")) return true;
  const Handle coordinates(H5Dopen2(group.get(), "Coordinates", H5P_DEFAULT), H5Dclose);
  return coordinates.valid() && shapeOf(coordinates.get()).first == 0;
}

// One file's share of a snapshot as readFile reads it: where its rows go in the table, and how.
struct FileRead {
  const std::string& path;
  const std::string& type;
  const Hdf5Selection& selection;
  PointTable& t;
  hsize_t n;             // its particles
  std::size_t before;    // the table's rows before them
  bool first, inPlace;   // the first file with particles; left in the file (FileShare)
  FileShare share;
  bool read(const std::string& property) const {
    return !selection.namesOnly && (!selection.wanted || selection.wanted->count(property));
  }
};

// A dataset of the particle group other than Coordinates: its columns the properties the load
// reads (into the table, or left in the file), the others listed as unread.
void readDataset(FileRead& f, hid_t group, const std::string& name) {
  const std::string full = f.type + "/" + name;
  const Handle d(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) return;  // a subgroup
  const std::pair<hsize_t, hsize_t> dims = shapeOf(d.get());
  const hsize_t rows = dims.first, columns = dims.second;
  if (rows == 0) return;   // not numeric, or of another rank
  if (rows != f.n)
    throw Error(FileLoc{f.path}, "dataset '" + full + "' has " + std::to_string(rows) +
                                     " rows for " + std::to_string(f.n) + " particles (" +
                                     f.share.coordinatesName + ")");
  std::vector<std::vector<double>*> targets;  // per column, null where not read
  for (hsize_t c = 0; c < columns; ++c) {
    const std::string property = columnName(name, c, columns);
    targets.push_back(nullptr);
    if (!f.read(property)) {
      f.t.unread.emplace(property, 0.0);
      continue;
    }
    if (!f.first && !f.t.properties.count(property))
      throw Error(FileLoc{f.path}, "dataset '" + full + "' is not in the snapshot's first file");
    std::vector<double>& values = f.t.properties[property].values;
    if (f.inPlace) {
      checkReadable(f.path, full, d.get(), rows, columns);
      f.share.properties[property] = plainColumn(f.path, d.get(), rows, columns, c);
      continue;
    }
    values.resize(f.before);  // a property of the first file only is caught by readFile
    targets.back() = &values;
  }
  if (std::ranges::none_of(targets, [](const auto* v) { return v != nullptr; })) return;
  if (columns == 1) {  // straight into the property
    readInto(f.path, full, d.get(), rows, 1, [&](std::size_t) {
      resizeHuge(*targets[0], f.before + rows);
      return targets[0]->data() + f.before;
    });
    return;
  }
  const std::vector<double> v = readAll(f.path, full, d.get(), rows, columns);
  for (hsize_t c = 0; c < columns; ++c)
    if (std::vector<double>* values = targets[c])
      for (hsize_t i = 0; i < rows; ++i)
        values->push_back(v[i * columns + c]);
}

// The file's Header (BoxSize, Code; the first file's attributes as metadata) and Units (the
// first file's, as metadata) into the table; returns its MassTable.
std::vector<double> readHeader(hid_t file, bool first, PointTable& t) {
  std::vector<double> massTable;
  if (hasLink(file, "Header")) {
    const Handle header(H5Gopen2(file, "Header", H5P_DEFAULT), H5Gclose);
    massTable = attribute(header.get(), "MassTable");
    const std::vector<double> box = attribute(header.get(), "BoxSize");
    if (box.size() == 1) t.boxSize = Vec3d{box[0], box[0], box[0]};
    if (box.size() == 3) t.boxSize = Vec3d{box[0], box[1], box[2]};
    t.code = textAttribute(header.get(), "Code");
    if (first) t.metadata = attributesOf(header.get(), "Header/");
  }
  if (first && hasLink(file, "Units")) {
    const Handle units(H5Gopen2(file, "Units", H5P_DEFAULT), H5Gclose);
    const PointMetadata u = attributesOf(units.get(), "Units/");
    t.metadata.insert(t.metadata.end(), u.begin(), u.end());
  }
  return massTable;
}

// One file's particles of `type` appended to `t` (properties in the set of the first file that
// has particles; `shared`: one file of several, which may hold none, emptyShare), the properties
// as `selection` asks.
void readFile(const std::string& path, const std::string& type, bool shared,
              const Hdf5Selection& selection, PointTable& t) {
  const Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid())
    throw Error(FileLoc{path}, "not an HDF5 file, or unreadable" + libhdf5Reason());
  if (shared && emptyShare(file.get(), type)) return;
  if (!hasLink(file.get(), type)) {
    std::string available;
    for (int k = 0; k < 6; ++k)
      if (const std::string g = "PartType" + std::to_string(k); hasLink(file.get(), g))
        available += (available.empty() ? "" : ", ") + g;
    throw Error(FileLoc{path}, "no group '" + type + "' (particle types in the file: " +
                                   (available.empty() ? std::string("none") : available) + ")");
  }
  const Handle group(H5Gopen2(file.get(), type.c_str(), H5P_DEFAULT), H5Gclose);
  if (!hasLink(group.get(), "Coordinates"))
    throw Error(FileLoc{path}, "no dataset '" + type + "/Coordinates'");
  const std::string coordinatesName = type + "/Coordinates";
  const Handle coordinates(H5Dopen2(group.get(), "Coordinates", H5P_DEFAULT), H5Dclose);
  // Named variables, not structured bindings: clang 14's lambdas cannot capture bindings.
  const std::pair<hsize_t, hsize_t> shape = shapeOf(coordinates.get());
  const hsize_t n = shape.first, three = shape.second;
  if (three != 3 || n == 0)
    throw Error(FileLoc{path}, "dataset '" + coordinatesName + "' must be N x 3 numbers");
  const int k = type[8] - '0';  // PartTypeK
  checkCount(path, "NumPart_ThisFile", headerCount(file.get(), "NumPart_ThisFile", k), type,
             static_cast<std::size_t>(n), "");
  const std::size_t before = t.rows();
  FileRead f{path, type, selection, t, n, before, before == 0,
             selection.inPlace && !selection.namesOnly,
             {path, coordinatesName, before, static_cast<std::size_t>(n), {}, {}}};
  if (selection.namesOnly || f.inPlace) {
    checkReadable(path, coordinatesName, coordinates.get(), n, 3);
    for (hsize_t c = 0; f.inPlace && c < 3; ++c)
      f.share.coordinates[c] = plainColumn(path, coordinates.get(), n, 3, c);
  } else {
    static_assert(sizeof(Vec3d) == 3 * sizeof(double));
    readInto(path, coordinatesName, coordinates.get(), n, 3, [&](std::size_t) {
      resizeHuge(t.positions, before + n);
      return &t.positions[before].x;
    });
    for (std::size_t i = 0; i < n; ++i)
      if (!isFinite(t.positions[before + i]))
        throw Error(FileLoc{path}, "dataset '" + coordinatesName + "': particle " +
                                       std::to_string(i) + " has a non-finite coordinate");
  }
  for (const std::string& name : linkNames(group.get()))
    if (name != "Coordinates") readDataset(f, group.get(), name);
  const std::vector<double> massTable = readHeader(file.get(), f.first, t);
  if (!hasLink(group.get(), "Masses") && k >= 0 && k < static_cast<int>(massTable.size()) &&
      massTable[static_cast<std::size_t>(k)] > 0) {
    const double mass = massTable[static_cast<std::size_t>(k)];
    if (!f.read("Masses")) {
      t.unread.emplace("Masses", 0.0);
    } else if (f.inPlace) {
      f.share.properties["Masses"] = FileColumn{0, 0, 1, 0, mass};
      t.properties["Masses"];
    } else {
      t.properties["Masses"].values.resize(t.positions.size(), mass);
    }
  }
  for (const auto& [property, raw] : t.properties)
    if (f.inPlace ? !f.share.properties.count(property) : raw.values.size() != t.positions.size())
      throw Error(FileLoc{path}, "dataset '" + type + "/" + property.substr(0, property.find('.')) +
                                     "' is missing from this file of the snapshot");
  if (f.inPlace) t.inPlace.push_back(std::move(f.share));
}

}  // namespace

PointTable readHdf5Snapshot(const std::string& path, const std::string& particleType,
                            const Hdf5Selection& selection) {
  const std::string type = particleType.empty() ? "PartType0" : particleType;
  if (!std::regex_match(type, std::regex("PartType[0-5]")))
    throw Error(FileLoc{path}, "particle type '" + type + "': expected PartType0 to PartType5");
  std::lock_guard<std::mutex> lock(hdf5Mutex());
  std::vector<std::string> files;
  double total = -1;  // what the header of `path` counts over the snapshot's files
  {
    const Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!file.valid())
      throw Error(FileLoc{path}, "not an HDF5 file, or unreadable" + libhdf5Reason());
    files = snapshotFiles(path, file.get());
    total = headerCount(file.get(), "NumPart_Total", type[8] - '0');
  }
  PointTable t;
  const auto readFiles = [&](const Hdf5Selection& as) {
    for (std::size_t k = 0; k < files.size(); ++k) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(files[k], ec))
        throw Error(FileLoc{path}, "file " + std::to_string(k) + " of the snapshot, '" +
                                       files[k] + "', is missing");
      readFile(files[k], type, files.size() > 1, as, t);
      if (as.namesOnly && !t.unread.empty()) return;  // the catalogue: one file's names
    }
  };
  try {
    readFiles(selection);
  } catch (const NotPlain&) {
    t = PointTable{};
    readFiles({selection.wanted, false, false});
  }
  if (selection.namesOnly) return t;
  checkCount(path, "NumPart_Total", total, type, t.rows(),
             files.size() > 1 ? " in the snapshot's " + std::to_string(files.size()) + " files"
                              : std::string());
  return t;
}

}  // namespace pbvo::detail
