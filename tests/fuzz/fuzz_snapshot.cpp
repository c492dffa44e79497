// libFuzzer harness: HDF5 particle snapshots (points/hdf5_reader.cpp), structure-aware. Fuzzing
// libhdf5's binary format would mostly find libhdf5's bugs; pbvo's part is what it does with
// whatever a valid file holds. So the bytes describe a snapshot (Header attributes of any type,
// length and value; PartType groups present or not; datasets of any type, rank, shape and
// values; one file or two), libhdf5 writes it, and loadPointSet reads it with options the bytes
// choose. A pbvo::Error naming the snapshot's folder is a pass; any other exception, a sanitizer
// report, an error that names no file, or a loaded point that is not finite is a finding.
//
// The bytes are read front to back, 0 once they run out, and 0 always means the ordinary choice,
// so that the seeds of scripts/fuzz can be written by hand (all zeros: one Gadget file, 8 gas
// particles with Coordinates, SmoothingLength and Density, loaded with those as radius and
// value):
//   options    particle type, radius, value, weights, support, periodic: a byte each (and the
//              values of any constants they choose)
//   snapshot   bit 0: two files (snap.0/.1.hdf5), bit 1: load the second, bits 2-5 = 15: cut the
//              file loaded to (the byte after the files) / 256 of its size
//   per file   group mask (bit k flips PartType k; PartType0 is there by default), then per group
//              a row count and one byte per dataset of kDatasets (bit 0 flips its presence,
//              bits 1-3 the stored type, bits 4-7 the shape), then the Header: a byte per
//              attribute of kHeader (bit 0: absent, bits 1-3: type, bits 4-7: length) and Code.
// Values take one byte each: 0 the ordinary value, < 0xF0 a small positive one, else kSpecial.
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "fuzz_input.hpp"
#include "pbvo/core/error.hpp"
#include "pbvo/points/point_io.hpp"

namespace {

struct Bytes {
  const std::uint8_t* data;
  std::size_t size;
  std::uint8_t next() {
    if (size == 0) return 0;
    --size;
    return *data++;
  }
};

constexpr double kInf = std::numeric_limits<double>::infinity();
// Not finite, zeros, negative, extreme, denormal, beyond float (4e38) and int64 (9.3e18), counts.
const double kSpecial[16] = {std::nan(""), kInf, -kInf,        0,      -0.0, -1,  1e300, -1e300,
                             1e-310,       4e38, 4294967296.0, 9.3e18, 1e12, 1e9, 0.5,   -1e-3};

double value(Bytes& in, double ordinary) {
  const std::uint8_t b = in.next();
  return b == 0 ? ordinary : b < 0xF0 ? b / 16.0 : kSpecial[b - 0xF0];
}

// The stored type: libhdf5 converts the doubles written (saturating integers).
hid_t storedType(int k) {
  const hid_t types[] = {H5T_IEEE_F32LE, H5T_IEEE_F64LE, H5T_STD_I32LE, H5T_STD_I64LE,
                         H5T_STD_U8LE};
  return types[k % 5];
}

// An HDF5 identifier, closed at the end of its scope.
struct Id {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Id() {
    if (id >= 0) close(id);
  }
  operator hid_t() const { return id; }
};

// The values of a dataset or attribute of `dims` (none: a scalar), ordinary(row, column) where
// the bytes say 0.
template <class Ordinary>
std::vector<double> values(Bytes& in, const std::vector<hsize_t>& dims, Ordinary ordinary) {
  hsize_t n = 1;
  for (const hsize_t d : dims)
    n *= d;
  const hsize_t columns = dims.size() == 2 ? dims[1] : 1;
  std::vector<double> v(n);
  for (hsize_t i = 0; i < n; ++i)
    v[i] = value(in, ordinary(i / columns, i % columns));
  return v;
}

const char* const kDatasets[] = {"Coordinates",      "SmoothingLength", "Density",
                                 "SmoothingLengths", "Densities",       "Masses",
                                 "InternalEnergy",   "Velocities",      "ParticleIDs"};

double ordinaryData(const std::string& name, hsize_t row, hsize_t column) {
  if (name == "Coordinates") return static_cast<double>((row * 37 + column * 11) % 100) / 10;
  if (name == "Masses") return 0.01;
  return name == "ParticleIDs" ? static_cast<double>(row) : 1.0;
}

void writeDataset(Bytes& in, hid_t group, const std::string& name, hsize_t rows) {
  const std::uint8_t b = in.next();
  if (((b & 1) != 0) == (name == "Coordinates" || name == "SmoothingLength" || name == "Density"))
    return;  // the Gadget trio is there unless flipped, the others only when flipped
  const hsize_t natural = name == "Coordinates" || name == "Velocities" ? 3 : 1;
  std::vector<hsize_t> dims =
      natural == 1 ? std::vector<hsize_t>{rows} : std::vector{rows, natural};
  bool unwritten = false;
  switch ((b >> 4) % 8) {
    case 3:
      dims[0] = std::vector<hsize_t>{0, rows + 1, rows ? rows - 1 : 2, rows / 2}[in.next() % 4];
      break;
    case 4:
      dims = {rows, std::vector<hsize_t>{1, 2, 4, 3}[in.next() % 4]};
      break;
    case 5:
      dims = {rows, 2, 2};
      break;
    case 6:
      dims = {};  // a scalar
      break;
    case 7:  // a count no file could hold, left to the fill value (chunks never written)
      dims[0] = std::vector<hsize_t>{hsize_t{1} << 28, hsize_t{1} << 31, hsize_t{1} << 32,
                                     hsize_t{1} << 40}[in.next() % 4];
      unwritten = true;
      break;
    default:
      break;
  }
  const Id space{dims.empty()
                     ? H5Screate(H5S_SCALAR)
                     : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                 H5Sclose};
  const Id dcpl{H5Pcreate(H5P_DATASET_CREATE), H5Pclose};
  if (unwritten) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = 64;
    H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  }
  const Id d{H5Dcreate2(group, name.c_str(), storedType((b >> 1) & 7), space, H5P_DEFAULT, dcpl,
                        H5P_DEFAULT),
             H5Dclose};
  if (unwritten || d < 0) return;
  const std::vector<double> v =
      values(in, dims, [&](hsize_t r, hsize_t c) { return ordinaryData(name, r, c); });
  if (!v.empty()) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
}

const char* const kHeader[] = {"NumPart_ThisFile",
                               "NumPart_Total",
                               "NumPart_Total_HighWord",
                               "NumFilesPerSnapshot",
                               "MassTable",
                               "BoxSize",
                               "Time"};

// The consistent value of element k of header attribute `attribute` (counts: rows per type).
double ordinaryHeader(int attribute, hsize_t k, const hsize_t* counts, int files) {
  const double n = k < 6 ? static_cast<double>(counts[k]) : 0;
  const double ordinary[] = {n, n * files, 0, double(files), 0.01, 10, 0};
  return ordinary[attribute];
}

void writeCode(Bytes& in, hid_t header) {
  const int kind = in.next() % 6;  // absent, "SWIFT" fixed/variable, "Gadget", "" variable, 7
  if (kind == 0) return;
  const Id scalar{H5Screate(H5S_SCALAR), H5Sclose};
  if (kind == 5) {
    const double seven = 7;
    const Id a{H5Acreate2(header, "Code", H5T_STD_I32LE, scalar, H5P_DEFAULT, H5P_DEFAULT),
               H5Aclose};
    H5Awrite(a, H5T_NATIVE_DOUBLE, &seven);
    return;
  }
  const char* text = kind == 3 ? "Gadget" : kind == 4 ? "" : "SWIFT";
  const bool variable = kind == 2 || kind == 4;
  const Id type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type, variable ? H5T_VARIABLE : std::string(text).size());
  const Id a{H5Acreate2(header, "Code", type, scalar, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (variable)
    H5Awrite(a, type, &text);
  else
    H5Awrite(a, type, text);
}

void writeHeader(Bytes& in, hid_t file, const hsize_t* counts, int files) {
  const Id header{H5Gcreate2(file, "Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose};
  for (int k = 0; k < 7; ++k) {
    const std::uint8_t b = in.next();
    if (b & 1) continue;
    const int shape = b >> 4;  // 0: as Gadget writes it, 1: scalar, else shape - 2 values
    const bool array = k == 0 || k == 1 || k == 2 || k == 4;
    std::vector<hsize_t> dims;
    if (shape == 0 && array) dims = {6};
    if (shape >= 2) dims = {static_cast<hsize_t>(shape - 2)};
    const Id space{dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims.data(), nullptr),
                   H5Sclose};
    const std::vector<double> v =
        values(in, dims, [&](hsize_t i, hsize_t) { return ordinaryHeader(k, i, counts, files); });
    const Id a{
        H5Acreate2(header, kHeader[k], storedType((b >> 1) & 7), space, H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose};
    if (!v.empty()) H5Awrite(a, H5T_NATIVE_DOUBLE, v.data());
  }
  writeCode(in, header);
}

void writeFile(Bytes& in, const std::string& path, int files) {
  const Id file{H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose};
  const std::uint8_t mask = in.next() ^ 1;
  hsize_t counts[6];
  for (int k = 0; k < 6; ++k) {
    counts[k] = 0;
    if (!(mask >> k & 1)) continue;
    counts[k] = (8 + in.next()) % 20;
    const std::string name = "PartType" + std::to_string(k);
    const Id group{H5Gcreate2(file, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose};
    for (const char* dataset : kDatasets)
      writeDataset(in, group, dataset, counts[k]);
  }
  writeHeader(in, file, counts, files);
}

// The load options of the first six bytes; an Error (a constant that is not finite) skips the
// input: it is the options' check, not the reader's.
pbvo::PointLoadOptions options(Bytes& in) {
  using pbvo::AttributeSource;
  pbvo::PointLoadOptions o;
  const char* const types[] = {"", "PartType0", "PartType1", "PartType5", "PartType6"};
  o.particleType = types[in.next() % 5];
  const char* const radii[] = {"SmoothingLength", "SmoothingLengths", "Density"};
  const int r = in.next() % 6;  // those, a constant, the spacing, unset (pscale or radius: none)
  if (r < 3) o.radius = AttributeSource::property(radii[r]);
  if (r == 3) o.radius = AttributeSource::constant(value(in, 0.5));
  o.radiusFromSpacing = r == 4;
  const char* const values[] = {"Density",      "",       "InternalEnergy",
                                "Velocities.y", "Masses", "ParticleIDs"};
  if (const int v = in.next() % 6; v != 1) o.value = AttributeSource::property(values[v]);
  const std::uint8_t w = in.next();
  o.particleWeights = w & 1;
  if ((w >> 1) % 3 == 1) o.mass = AttributeSource::property("Masses");
  if ((w >> 1) % 3 == 2) o.mass = AttributeSource::constant(value(in, 1));
  if ((w >> 3) % 3 == 1) o.density = AttributeSource::property("Densities");
  if ((w >> 3) % 3 == 2) o.density = AttributeSource::constant(value(in, 1));
  const int support = in.next() % 6;  // H = h, 2h, gamma h; auto with a gamma, without; any
  const double scales[] = {1, 2, 1.825742};
  if (support < 3) o.supportScale = scales[support];
  o.supportFromFile = support == 3 || support == 4;
  if (support == 3) o.kernelGamma = 1.825742;
  if (support == 5) o.supportScale = value(in, 1);
  const std::uint8_t p = in.next();
  o.periodic = p & 1;
  if (p & 2) {
    const double lo = value(in, 0), hi = value(in, 10);
    o.periodicBox = pbvo::Box3d{{lo, lo, lo}, {hi, hi, hi}};
  }
  return o;
}

[[noreturn]] void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz_snapshot: %s\n", what.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0;  // no error stacks
  (void)quiet;
  Bytes in{data, size};
  pbvo::PointLoadOptions o;
  try {
    o = options(in);
  } catch (const pbvo::Error&) {
    return 0;
  }
  const std::filesystem::path& dir = pbvo::fuzz::inputDir();
  std::error_code ec;
  for (const char* stale : {"snap.hdf5", "snap.0.hdf5", "snap.1.hdf5"})
    std::filesystem::remove(dir / stale, ec);
  const std::uint8_t s = in.next();
  const int files = (s & 1) ? 2 : 1;
  std::vector<std::string> paths;
  for (int k = 0; k < files; ++k)
    paths.push_back(
        (dir / (files == 1 ? "snap.hdf5" : "snap." + std::to_string(k) + ".hdf5")).string());
  for (const std::string& p : paths)
    writeFile(in, p, files);
  const std::string& path = paths[(s >> 1 & 1) % files];
  if ((s >> 2) % 16 == 15)
    std::filesystem::resize_file(path, std::filesystem::file_size(path) * in.next() / 256, ec);
  try {
    const pbvo::PointSet points = pbvo::loadPointSet(path, o);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const pbvo::Vec3d q = points.position(i);
      const double r = points.radius(i);
      if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(r) &&
            r > 0 && std::isfinite(points.value(i))) ||
          (points.hasWeights() && !(std::isfinite(points.weight(i)) && points.weight(i) > 0)))
        finding("point " + std::to_string(i) + " loaded with a non-finite attribute");
    }
  } catch (const pbvo::Error& e) {
    if (std::string(e.what()).find(dir.string()) == std::string::npos)
      finding(std::string("an error that names no file of the snapshot: ") + e.what());
  }
  return 0;
}
