// The VTK reader module (vtk_module.hpp): VTK's own readers of .vti, legacy .vtk and .mha/.mhd
// volumes and .vtp/.vtu point sets. VTK reports problems through its output window
// and an error flag rather than exceptions: both are collected into the returned message.
#include <vtkAlgorithm.h>
#include <vtkDataArray.h>
#include <vtkGenericDataObjectReader.h>
#include <vtkImageData.h>
#include <vtkLogger.h>
#include <vtkMatrix3x3.h>
#include <vtkMetaImageReader.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPointSet.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStringOutputWindow.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <mutex>

#include "core/vtk_module.hpp"

namespace {

using pbvo::detail::VtkPoints;
using pbvo::detail::VtkVolume;

std::string lowerEnding(const std::string& path, std::size_t n) {
  std::string name = std::filesystem::path(path).filename().string();
  for (char& c : name)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name.size() >= n ? name.substr(name.size() - n) : name;
}

// VTK's messages of one read, captured (VTK's output window is global: reads are serialised).
class CapturedVtkMessages {
 public:
  CapturedVtkMessages() : lock_(mutex()) {
    vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);  // VTK's log repeats the messages
    window_->SetDisplayModeToNever();
    vtkOutputWindow::SetInstance(window_);
  }
  ~CapturedVtkMessages() { vtkOutputWindow::SetInstance(nullptr); }
  std::string text() const {
    std::string t = window_->GetOutput();
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back())))
      t.pop_back();
    return t;
  }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  vtkNew<vtkStringOutputWindow> window_;
};

// The reader's output after Update(), or "" and the error in `error`.
std::string failed(vtkAlgorithm* reader, const CapturedVtkMessages& messages) {
  if (reader->GetErrorCode() == 0 && messages.text().find("ERROR") == std::string::npos)
    return "";
  const std::string text = messages.text();
  const std::size_t at = text.find("ERROR");
  return "VTK could not read the file" +
         (text.empty() ? std::string() : ": " + text.substr(at == std::string::npos ? 0 : at));
}

// A VTK reader of `path`, updated: its output (kept alive by `reader`).
template <class Reader>
auto updated(const std::string& path, vtkSmartPointer<vtkAlgorithm>& reader) {
  auto r = vtkSmartPointer<Reader>::New();
  r->SetFileName(path.c_str());
  r->Update();
  reader = r;
  return r->GetOutput();
}

vtkSmartPointer<vtkImageData> readImage(const std::string& path, std::string& error) {
  const CapturedVtkMessages messages;
  vtkSmartPointer<vtkAlgorithm> reader;
  vtkImageData* image = nullptr;
  if (lowerEnding(path, 4) == ".vti") {
    image = updated<vtkXMLImageDataReader>(path, reader);
  } else if (lowerEnding(path, 4) == ".mha" || lowerEnding(path, 4) == ".mhd") {
    image = updated<vtkMetaImageReader>(path, reader);
  } else {
    vtkDataObject* data = updated<vtkGenericDataObjectReader>(path, reader);
    if (!vtkGenericDataObjectReader::SafeDownCast(reader)->IsFileStructuredPoints() &&
        reader->GetErrorCode() == 0) {
      error = "a legacy VTK file of other data than structured points (volumes are read from "
              "STRUCTURED_POINTS)";
      return nullptr;
    }
    image = vtkImageData::SafeDownCast(data);
  }
  error = failed(reader, messages);
  if (error.empty() && image == nullptr) error = "VTK read no image data";
  return error.empty() ? vtkSmartPointer<vtkImageData>(image) : nullptr;
}

// The one-component point-data array of a volume: the active scalars, else the only array.
vtkDataArray* scalarsOf(vtkImageData* image, std::string& error) {
  vtkPointData* pd = image->GetPointData();
  vtkDataArray* a = pd->GetScalars();
  if (a == nullptr && pd->GetNumberOfArrays() == 1) a = pd->GetArray(0);
  if (a == nullptr) {
    error = "no point-data scalars (" + std::to_string(pd->GetNumberOfArrays()) +
            " point-data arrays, none marked as the scalars)";
    return nullptr;
  }
  if (a->GetNumberOfComponents() != 1)
    error = "the scalars '" + std::string(a->GetName() ? a->GetName() : "") + "' have " +
            std::to_string(a->GetNumberOfComponents()) + " components (a volume needs one)";
  return error.empty() ? a : nullptr;
}

std::string readVolume(const std::string& path, VtkVolume& out) {
  std::string error;
  const vtkSmartPointer<vtkImageData> image = readImage(path, error);
  if (!image) return error;
  vtkDataArray* scalars = scalarsOf(image, error);
  if (!scalars) return error;
  int extent[6];
  image->GetExtent(extent);
  for (int a = 0; a < 3; ++a) {
    out.dims[a] = static_cast<std::int64_t>(extent[2 * a + 1]) - extent[2 * a] + 1;
    out.first[a] = extent[2 * a];
    out.spacing[a] = image->GetSpacing()[a];
    out.origin[a] = image->GetOrigin()[a];
  }
  const vtkMatrix3x3* d = image->GetDirectionMatrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      out.direction[3 * r + c] = d->GetElement(r, c);
  out.array = scalars->GetName() ? scalars->GetName() : "";
  const vtkIdType n = scalars->GetNumberOfTuples();
  if (n != out.dims[0] * out.dims[1] * out.dims[2])
    return "the scalars hold " + std::to_string(n) + " values for " +
           std::to_string(out.dims[0] * out.dims[1] * out.dims[2]) + " voxels";
  out.values.resize(static_cast<std::size_t>(n));
  for (vtkIdType i = 0; i < n; ++i)
    out.values[static_cast<std::size_t>(i)] = static_cast<float>(scalars->GetTuple1(i));
  return "";
}

// An integer array's largest value (for colours scaled to [0, 1]), 0 for floating types.
double integerMaxOf(vtkDataArray* a) {
  switch (a->GetDataType()) {
    case VTK_UNSIGNED_CHAR:
    case VTK_CHAR:
    case VTK_SIGNED_CHAR:
    case VTK_UNSIGNED_SHORT:
    case VTK_SHORT:
    case VTK_UNSIGNED_INT:
    case VTK_INT:
      return a->GetDataTypeMax();
    default:
      return 0;
  }
}

bool isColour(vtkDataArray* a) {
  std::string name = a->GetName() ? a->GetName() : "";
  for (char& c : name)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const int k = a->GetNumberOfComponents();
  return (k == 3 || k == 4) && a->GetDataType() == VTK_UNSIGNED_CHAR &&
         (name == "rgb" || name == "rgba" || name == "colors" || name == "colours" ||
          name == "cd" || name == "color");
}

std::string readPoints(const std::string& path, VtkPoints& out) {
  const CapturedVtkMessages messages;
  vtkSmartPointer<vtkAlgorithm> reader;
  vtkPointSet* set = lowerEnding(path, 4) == ".vtp"
                         ? static_cast<vtkPointSet*>(updated<vtkXMLPolyDataReader>(path, reader))
                         : updated<vtkXMLUnstructuredGridReader>(path, reader);
  if (std::string error = failed(reader, messages); !error.empty()) return error;
  if (set == nullptr || set->GetPoints() == nullptr) return "VTK read no points";
  const vtkIdType n = set->GetNumberOfPoints();
  out.positions.resize(static_cast<std::size_t>(n));
  for (vtkIdType i = 0; i < n; ++i)
    set->GetPoint(i, out.positions[static_cast<std::size_t>(i)].data());
  vtkPointData* pd = set->GetPointData();
  for (int k = 0; k < pd->GetNumberOfArrays(); ++k) {
    vtkDataArray* a = pd->GetArray(k);
    if (a == nullptr || a->GetNumberOfTuples() != n) continue;  // string arrays and the like
    const std::string name = a->GetName() ? a->GetName() : "array" + std::to_string(k);
    const int components = a->GetNumberOfComponents();
    const bool colour = isColour(a);
    for (int c = 0; c < (colour ? 3 : components); ++c) {
      VtkPoints::Array column;
      column.name = colour                                   ? std::string(c == 0   ? "red"
                                                                           : c == 1 ? "green"
                                                                                    : "blue")
                    : components == 1 ? name
                                      : name + "_" + std::to_string(c);
      column.integerMax = integerMaxOf(a);
      column.values.resize(static_cast<std::size_t>(n));
      for (vtkIdType i = 0; i < n; ++i)
        column.values[static_cast<std::size_t>(i)] = a->GetComponent(i, c);
      out.arrays.push_back(std::move(column));
    }
  }
  return "";
}

const pbvo::detail::VtkReaders kReaders{&readVolume, &readPoints};

}  // namespace

extern "C" __attribute__((visibility("default"))) const pbvo::detail::VtkReaders*
pbvo_vtk_readers() {
  return &kReaders;
}
