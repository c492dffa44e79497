// inPlaceSource and inPlaceBounds (file_columns.hpp).
#include "points/file_columns.hpp"

#include <fcntl.h>
#include <tbb/enumerable_thread_specific.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

namespace pbvo::detail {

namespace {

// A file opened for one chunk's reads (chunks run in parallel, and a multi-file snapshot may
// have more files than a process may hold open).
class OpenFile {
 public:
  explicit OpenFile(const std::string& path)
      : path_(path), fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {
    if (fd_ < 0) throw Error(FileLoc{path}, "cannot open the file for reading");
  }
  OpenFile(const OpenFile&) = delete;
  OpenFile& operator=(const OpenFile&) = delete;
  ~OpenFile() { ::close(fd_); }

  // Bytes [at, at + n) into out.
  void read(std::uint64_t at, std::size_t n, unsigned char* out, const std::string& what) const {
    for (std::size_t done = 0; done < n;) {
      const ssize_t got = ::pread(fd_, out + done, n - done, static_cast<off_t>(at + done));
      if (got <= 0)
        throw Error(FileLoc{path_}, what + ": the file ends inside it, or cannot be read");
      done += static_cast<std::size_t>(got);
    }
  }

 private:
  std::string path_;
  int fd_;
};

// One chunk: rows [first, first + count) of a share.
struct Chunk {
  const FileShare* share;
  std::size_t first, count;
};

std::vector<Chunk> chunksOf(const PointTable& table) {
  std::vector<Chunk> chunks;
  for (const FileShare& s : table.inPlace)
    for (std::size_t first = 0; first < s.rows; first += kChunkPoints)
      chunks.push_back({&s, first, std::min(kChunkPoints, s.rows - first)});
  return chunks;
}

// A chunk's values of its columns, decoded to doubles; the bytes of a dataset's rows are read
// once for all its columns (x, y and z of the coordinates).
class ChunkReader {
 public:
  void start(const Chunk& c) {
    chunk_ = c;
    file_.emplace(c.share->path);
    readOffset_ = ~std::uint64_t{0};
  }

  // Column c's values of the chunk's rows into out (`what` names it in messages).
  void values(const FileColumn& c, const std::string& what, std::vector<double>& out) {
    out.resize(chunk_.count);
    if (c.size == 0) {
      std::fill(out.begin(), out.end(), c.constant);
      return;
    }
    const std::size_t row = std::size_t{c.columns} * c.size;
    const std::uint64_t at = c.offset + chunk_.first * row;
    if (at != readOffset_ || bytes_.size() != chunk_.count * row) {
      bytes_.resize(chunk_.count * row);
      file_->read(at, bytes_.size(), bytes_.data(), what);
      readOffset_ = at;
    }
    const unsigned char* p = bytes_.data() + std::size_t{c.column} * c.size;
    for (std::size_t j = 0; j < chunk_.count; ++j, p += row) {
      if (c.size == 4) {
        float f;
        std::memcpy(&f, p, sizeof f);
        out[j] = f;
      } else {
        std::memcpy(&out[j], p, sizeof(double));
      }
    }
  }

  // The chunk's positions into out, each finite.
  void positions(std::vector<Vec3d>& out) {
    const FileShare& s = *chunk_.share;
    const std::string what = "dataset '" + s.coordinatesName + "'";
    for (int k = 0; k < 3; ++k) values(s.coordinates[k], what, axes_[k]);
    out.resize(chunk_.count);
    for (std::size_t j = 0; j < chunk_.count; ++j) {
      out[j] = {axes_[0][j], axes_[1][j], axes_[2][j]};
      if (!isFinite(out[j]))
        throw Error(FileLoc{s.path}, what + ": particle " + std::to_string(chunk_.first + j) +
                                         " has a non-finite coordinate");
    }
  }

 private:
  Chunk chunk_{};
  std::optional<OpenFile> file_;
  std::vector<unsigned char> bytes_;
  std::uint64_t readOffset_ = 0;
  std::vector<double> axes_[3];
};

class InPlaceSource final : public PointSource {
 public:
  InPlaceSource(const PointTable& table, AttributePlan plan)
      : table_(table), plan_(std::move(plan)), chunks_(chunksOf(table)) {}
  std::size_t size() const override { return table_.rows(); }
  bool hasColors() const override { return plan_.colors != AttributePlan::Colors::None; }
  bool hasWeights() const override { return plan_.weights; }

  void forEachChunk(const std::function<void(const PointChunk&)>& consume) const override {
    struct Buffers {
      ChunkReader reader;
      std::vector<Vec3d> positions;
      std::vector<std::vector<double>> columns;
      std::vector<double> raw;
      PointArrays arrays;
    };
    tbb::enumerable_thread_specific<Buffers> buffers;
    const std::size_t n = plan_.properties.size();
    forEachChunkInOrder(chunks_.size(), [&](std::size_t k) {
      const Chunk& c = chunks_[k];
      Buffers& b = buffers.local();
      b.reader.start(c);
      b.reader.positions(b.positions);
      b.columns.resize(n);
      for (std::size_t p = 0; p < n; ++p) {
        const std::string& name = plan_.properties[p];
        b.reader.values(c.share->properties.at(name), "property '" + name + "'", b.columns[p]);
      }
      b.raw.resize(n);
      plan_.allocate(c.count, b.arrays);
      const std::size_t first = c.share->first + c.first;
      for (std::size_t j = 0; j < c.count; ++j) {
        for (std::size_t p = 0; p < n; ++p) b.raw[p] = b.columns[p][j];
        plan_.apply(first + j, j, b.positions[j], b.raw.data(), b.arrays);
      }
      const PointArrays& a = b.arrays;
      consume(PointChunk{first, c.count, a.positions.data(), a.radii.data(), a.values.data(),
                         hasColors() ? a.colors.data() : nullptr,
                         hasWeights() ? a.weights.data() : nullptr});
    });
  }

 private:
  const PointTable& table_;
  AttributePlan plan_;
  std::vector<Chunk> chunks_;
};

}  // namespace

std::unique_ptr<PointSource> inPlaceSource(const PointTable& table, AttributePlan plan) {
  return std::make_unique<InPlaceSource>(table, std::move(plan));
}

Box3d inPlaceBounds(const PointTable& table) {
  const std::vector<Chunk> chunks = chunksOf(table);
  struct Local {
    ChunkReader reader;
    std::vector<double> axes[3];
    Box3d box;
  };
  tbb::enumerable_thread_specific<Local> locals;
  forEachChunkInOrder(chunks.size(), [&](std::size_t k) {
    Local& l = locals.local();
    l.reader.start(chunks[k]);
    const FileShare& s = *chunks[k].share;
    for (int a = 0; a < 3; ++a)
      l.reader.values(s.coordinates[a], "dataset '" + s.coordinatesName + "'", l.axes[a]);
    for (std::size_t j = 0; j < chunks[k].count; ++j)
      if (const Vec3d p{l.axes[0][j], l.axes[1][j], l.axes[2][j]}; isFinite(p)) l.box.expand(p);
  });
  Box3d all;
  for (const Local& l : locals)
    if (!l.box.empty()) {
      all.expand(l.box.lo);
      all.expand(l.box.hi);
    }
  return all;
}

}  // namespace pbvo::detail
