// pbvo.VideoWriter: frames (render()'s RGBA arrays) encoded into a video file through FFmpeg's
// libraries (pbvo/core/video.hpp); a context manager that finishes the file on a normal exit and
// leaves none on an exception.
#include "pbvo/core/video.hpp"

#include <pybind11/stl.h>

#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"

namespace pbvo::python {

namespace {

// The writer until it is finished or abandoned (then the partial file is gone).
struct PyVideoWriter {
  std::unique_ptr<VideoWriter> writer;
  VideoWriter& open() {
    if (!writer) throw py::value_error("the video is finished or closed");
    return *writer;
  }
};

std::unique_ptr<PyVideoWriter> newWriter(const std::string& path, int width, int height,
                                         double rate, std::optional<int> quality,
                                         const std::string& codec) {
  VideoSettings s;
  s.rate = rate;
  s.quality = quality.value_or(-1);
  s.codec = codec;
  auto w = std::make_unique<PyVideoWriter>();
  w->writer = std::make_unique<VideoWriter>(path, width, height, s);  // pbvo.Error naming the file
  return w;
}

void addFrame(PyVideoWriter& w, const py::handle& rgbaArray, const py::handle& background) {
  VideoWriter& v = w.open();
  const auto rgba = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(
      floatArray(rgbaArray, "rgba", 3, 4));
  Image image(static_cast<int>(rgba.shape(1)), static_cast<int>(rgba.shape(0)), false);
  std::copy_n(rgba.data(), image.rgba.size(), image.rgba.begin());
  const Vec3d b = vec3(background, "background");
  py::gil_scoped_release release;
  v.add(image, {b.x, b.y, b.z});
}

void finish(PyVideoWriter& w) {
  VideoWriter& v = w.open();
  {
    py::gil_scoped_release release;
    v.finish();
  }
  w.writer.reset();
}

}  // namespace

void bindVideo(py::module_& m) {
  py::class_<PyVideoWriter>(m, "VideoWriter", R"doc(
Encodes frames of one size into a video file through FFmpeg's libraries: .mp4, .mov, .mkv
(H.264) or .webm (VP9), at `rate` frames per second and a constant quality (quality: the CRF,
lower is better; default 16 for H.264, 24 for VP9); codec 'h264' or 'vp9' (default: by the
extension). Each frame is composited over `background` as a PNG is, then Y'CbCr 4:2:0 (BT.709);
width and height must be even. The file appears when finish() is called (or the `with` block
ends without an exception); close() or an exception in the block leaves no file.)doc")
      .def(py::init(&newWriter), py::arg("path"), py::arg("width"), py::arg("height"),
           py::kw_only(), py::arg("rate") = 24.0, py::arg("quality") = py::none(),
           py::arg("codec") = "")
      .def("add", &addFrame, py::arg("rgba"), py::arg("background") = py::make_tuple(0, 0, 0),
           "Appends an (H, W, 4) premultiplied RGBA frame (render()'s rgba).")
      .def("finish", &finish, "Flushes the encoder and renames the file onto its path.")
      .def("close", [](PyVideoWriter& w) { w.writer.reset(); },
           "Abandons an unfinished video: its partial file is removed.")
      .def_property_readonly("codec", [](PyVideoWriter& w) { return w.open().codec(); })
      .def_property_readonly("quality", [](PyVideoWriter& w) { return w.open().quality(); })
      .def_property_readonly("frames", [](PyVideoWriter& w) { return w.open().framesWritten(); })
      .def("__enter__", [](PyVideoWriter& w) -> PyVideoWriter& { return w; },
           py::return_value_policy::reference_internal)
      .def("__exit__", [](PyVideoWriter& w, const py::object& type, const py::object&,
                          const py::object&) {
        if (type.is_none() && w.writer)
          finish(w);
        else
          w.writer.reset();
      });
}

}  // namespace pbvo::python
