# Finds every dependency of pbvo the standard way, working around the Debian 12 packaging quirks
# (each explained where it is fixed, once), so that targets below can link plainly.

find_package(Threads REQUIRED)
find_package(TBB REQUIRED CONFIG)

# Debian ships FindOpenVDB.cmake outside CMake's default module path.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB"
     "/usr/lib/cmake/OpenVDB" "/usr/local/lib/cmake/OpenVDB")
find_package(OpenVDB REQUIRED)

find_package(embree 3 REQUIRED)

find_package(OpenImageIO CONFIG REQUIRED)
# Debian's OpenImageIO target lists /usr/include/opencv4, which does not exist without OpenCV.
foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(_dirs OpenImageIO::OpenImageIO ${_prop})
  if(_dirs)
    list(FILTER _dirs EXCLUDE REGEX "opencv4")
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_prop} "${_dirs}")
  endif()
endforeach()

# Teem's nrrd library (NRRD volumes): Debian 12 installs libteem.so outside the multiarch folder
# and its TeemConfig.cmake sets no target, so it is found directly and wrapped in one.
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem PATHS /usr/lib REQUIRED)
if(NOT TARGET pbvo_teem)
  add_library(pbvo_teem INTERFACE IMPORTED)
  set_target_properties(pbvo_teem PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${TEEM_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${TEEM_LIBRARY}")
endif()

# VTK's IO for the VTK reader module only (lib/src/core/vtk_module.hpp says why it is a module).
find_package(VTK 9 REQUIRED COMPONENTS IOXML IOLegacy IOImage CommonCore CommonDataModel)

set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE ON)
find_package(CGAL REQUIRED)
# CGAL::TBB_support: CGAL's parallel algorithms (the Delaunay triangulation of field: delaunay)
# with TBB and tbbmalloc; for every CGAL translation unit alike, so the headers agree.
include(CGAL_TBB_support)

find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(yaml-cpp CONFIG REQUIRED)
find_package(nanoflann CONFIG REQUIRED)
# Debian 12's NIFTIConfig.cmake points at /usr/lib instead of the multiarch folder, so the
# nifti2 library is found directly and wrapped in an imported target.
find_package(ZLIB REQUIRED)
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
if(NOT TARGET pbvo_nifti2)
  add_library(pbvo_nifti2 INTERFACE IMPORTED)
  set_target_properties(pbvo_nifti2 PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${NIFTI_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${NIFTI2_LIBRARY};${NIFTI_ZNZ_LIBRARY};ZLIB::ZLIB;m")
endif()
# libhdf5's C API, the serial build (Debian's libhdf5-dev; its hdf5.pc may name the MPI one):
# particle snapshots (points/hdf5_reader.cpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PBVO_HDF5 REQUIRED IMPORTED_TARGET GLOBAL hdf5-serial)
# FFmpeg's libraries (Debian's libavcodec-dev, libavformat-dev, libswscale-dev): the video module
# only (core/video_ffmpeg.cpp).
pkg_check_modules(PBVO_FFMPEG REQUIRED IMPORTED_TARGET GLOBAL libavcodec libavformat libswscale
  libavutil)
# Highway (Debian's libhwy-dev): the projection's row loop, compiled per x86 target and chosen at
# run time (render/ball_rows.cpp).
find_package(hwy CONFIG REQUIRED)
# libdeflate (Debian's libdeflate-dev, no CMake package): pbvo's PNG encoder (core/png.cpp).
find_path(DEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
find_library(DEFLATE_LIBRARY deflate REQUIRED)
if(NOT TARGET pbvo_deflate)
  add_library(pbvo_deflate INTERFACE IMPORTED)
  set_target_properties(pbvo_deflate PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${DEFLATE_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${DEFLATE_LIBRARY}")
endif()
if(PBVO_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PBVO_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
# MPI is optional: with it cvg-render also renders distributed (mpirun -np N cvg-render ...).
if(PBVO_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
