// The pbvo extension module (_pbvo; the package pbvo/__init__.py re-exports it): pbvo.Error
// and the parts bound in the other files, one function per class (bindings.hpp).
#include "bindings.hpp"
#include "pbvo/version.hpp"

namespace pbvo::python {

namespace {

// pbvo.Error's location attributes from a FileLoc (None where unknown).
void locate(py::object& err, const Error& e) {
  const FileLoc& w = e.where();
  err.attr("message") = e.message();
  err.attr("file") = w.file.empty() ? py::object(py::none()) : py::object(py::str(w.file));
  err.attr("line") = w.line ? py::object(py::int_(w.line)) : py::object(py::none());
  err.attr("column") = w.column ? py::object(py::int_(w.column)) : py::object(py::none());
}

}  // namespace

void bindErrors(py::module_& m) {
  static py::exception<Error> type(m, "Error");
  type.doc() =
      "A pbvo error: str() is 'file:line:col: message' where the location is known, one line per "
      "error when a scene had several; attributes message, file, line, column (of the first "
      "error; None when unknown) and errors, every error found in one pass (each a pbvo.Error; "
      "[self] for a single one).";
  py::register_exception_translator([](std::exception_ptr p) {
    const py::object cls = type;  // the class, called to make an instance
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ErrorList& list) {
      py::object err = cls(list.what());
      locate(err, list.errors().empty() ? static_cast<const Error&>(list) : list.errors()[0]);
      py::list all;
      for (const Error& e : list.errors()) {
        py::object one = cls(e.what());
        locate(one, e);
        one.attr("errors") = py::list();
        all.append(one);
      }
      err.attr("errors") = all;
      PyErr_SetObject(type.ptr(), err.ptr());
    } catch (const Error& e) {
      py::object err = cls(e.what());
      locate(err, e);
      py::list all;
      all.append(err);
      err.attr("errors") = all;
      PyErr_SetObject(type.ptr(), err.ptr());
    }
  });
}

}  // namespace pbvo::python

PYBIND11_MODULE(_pbvo, m) {
  m.doc() = "pbvo: point-based volume objects in CVG scene graphs (the C++ library's bindings)";
  m.attr("__version__") = PBVO_VERSION_STRING;
  pbvo::python::bindErrors(m);
  pbvo::python::bindPointSet(m);
  pbvo::python::bindPointField(m);
  pbvo::python::bindIndexTypes(m);
  pbvo::python::bindExtract(m);
  pbvo::python::bindVolume(m);
  pbvo::python::bindScene(m);
  pbvo::python::bindSceneBuilder(m);
  pbvo::python::bindRendering(m);
  pbvo::python::bindVideo(m);
}
