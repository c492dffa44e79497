# Shared set-up for scripts/test and scripts/demo: packages, data, build. Sourced, not run.
# Idempotent: each step checks first and does nothing when its work is already done.

set -euo pipefail
PBVO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PBVO_BUILD_DIR:-$PBVO_ROOT/build}"
JOBS="${PBVO_JOBS:-$(nproc)}"
# ccache: hash paths relative to the checkout, so that a fresh clone elsewhere (CI) reuses the
# objects of earlier builds.
export CCACHE_BASEDIR="$PBVO_ROOT" CCACHE_NOHASHDIR=1

# Debian 12 packages pbvo needs to build, test and run.
PBVO_PACKAGES=(
  build-essential cmake ninja-build ccache python3 zlib1g-dev
  libopenvdb-dev libboost-iostreams-dev libembree-dev libopenimageio-dev openimageio-tools
  libcgal-dev libtbb-dev libcli11-dev libyaml-cpp-dev nlohmann-json3-dev libnanoflann-dev
  libdeflate-dev  # pbvo's PNG encoder
  libhdf5-dev python3-h5py python3-scipy  # particle snapshots (HDF5), and the tests' snapshot generator
  libnifti2-dev libgtest-dev libbenchmark-dev
  libvtk9-dev  # VTK's readers of .vti, .vtk, .mha/.mhd, .vtp, .vtu (the VTK module)
  libteem-dev  # Teem's nrrd library: .nrrd/.nhdr volumes
  libcgal-demo mricron-data libopenvdb-tools python3-matplotlib
  python3-vtk9  # benchmarks/run: the VTK peer
  python3-yt splash time  # benchmarks/run: the SPH peers (sph_peers.py; GNU time: their memory)
  libhwy-dev  # Highway: the projection's row loop (render/ball_rows.cpp)
  libavcodec-dev libavformat-dev libswscale-dev  # movies (core/video_ffmpeg.cpp)
  libsleef-dev pkg-config  # benchmarks: pbvo-simd-math (with Highway)
  libopenmpi-dev openmpi-bin  # cvg-render over MPI
  pybind11-dev python3-pybind11 python3-numpy python3-pytest  # the Python module
  dpkg-dev xz-utils  # scripts/test --tsan: apt-get source and dpkg-source of oneTBB
  universal-ctags  # scripts/function_lengths.py (a test: no function over 120 lines without a reason)
  libcpp-httplib-dev  # cvg-view's HTTP server
  chromium  # cvg-view's browser test (driven by playwright-core from npm, see ensure_browser_driver)
)

# The instrumented build (scripts/test --sanitize, scripts/fuzz) is clang's: libFuzzer is clang's,
# and clang compiles the OpenVDB units under ASan + UBSan about 40 % faster than GCC here.
PBVO_CLANG_PACKAGES=(clang libclang-rt-dev)
# One folder for the sanitized test suite and the fuzz harnesses: the library is compiled
# instrumented once (ASan + UBSan + libFuzzer's coverage), not once per script.
PBVO_ASAN_DIR="$PBVO_ROOT/build-asan"
PBVO_ASAN_SANITIZERS=address,undefined
PBVO_ASAN_OPTIONS=(-DPBVO_SANITIZE="$PBVO_ASAN_SANITIZERS" -DPBVO_FUZZ=ON -DPBVO_BUILD_BENCHMARKS=OFF)

say() { printf '\033[1m[pbvo]\033[0m %s\n' "$*" >&2; }

# ensure_packages [PACKAGE...]: installs those of the packages (PBVO_PACKAGES if none are named)
# that are missing.
ensure_packages() {
  local missing=() wanted=("$@")
  [ $# -gt 0 ] || wanted=("${PBVO_PACKAGES[@]}")
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  say "installing missing Debian packages: ${missing[*]}"
  local sudo=()
  [ "$(id -u)" -ne 0 ] && sudo=(sudo)
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# ensure_clang DIR: clang and its sanitizer runtimes for the build folder DIR; exports CC and CXX.
ensure_clang() {
  local dir="$1"
  ensure_packages "${PBVO_CLANG_PACKAGES[@]}"
  export CC=clang CXX=clang++
  # A build folder configured by another compiler is configured again (CMake keeps its compiler).
  if [ -f "$dir/CMakeCache.txt" ] && ! grep -q "^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++" "$dir/CMakeCache.txt"; then
    say "$dir was configured with another compiler: configuring it again with clang"
    rm -rf "$dir/CMakeCache.txt" "$dir/CMakeFiles"
  fi
}

# playwright-core, which drives Debian's Chromium in cvg-view's browser test, from the npm
# registry into $BUILD_DIR/node (nothing in the source tree; it downloads no browser of its own:
# the test points it at /usr/bin/chromium). Without node and npm, or when the install fails, the
# test reports itself skipped and says why.
PBVO_PLAYWRIGHT="playwright-core@1.66.1"
ensure_browser_driver() {
  local dir="$BUILD_DIR/node"
  [ -f "$dir/node_modules/playwright-core/package.json" ] && return 0
  if ! command -v npm >/dev/null; then
    say "npm is missing: the browser test will be skipped"
    return 0
  fi
  mkdir -p "$dir"
  npm install --prefix "$dir" --no-save --no-package-lock --no-audit --no-fund --silent \
    "$PBVO_PLAYWRIGHT" || say "npm could not install $PBVO_PLAYWRIGHT: the browser test will be skipped"
}

# Real volume data from Debian packages, copied into the ignored part of data/: the MRI head of
# mricron-data and the CT skull and meshes of libcgal-demo's data archive. (The Stanford bunny,
# data/stanford-bunny/, is committed.)
ensure_data() {
  local mri="$PBVO_ROOT/data/mri/ch2.nii.gz" src="/usr/share/mricron/templates/ch2.nii.gz"
  if [ ! -f "$mri" ]; then
    if [ -f "$src" ]; then
      mkdir -p "$PBVO_ROOT/data/mri" && cp "$src" "$mri"
    else
      say "WARNING: $src missing (Debian package mricron-data)"
    fi
  fi
  local cgal="$PBVO_ROOT/data/cgal" archive="/usr/share/doc/libcgal-dev/data.tar.gz"
  if [ ! -f "$cgal/images/skull_2.9.inr" ]; then
    if [ -f "$archive" ]; then
      mkdir -p "$cgal"
      tar -xzf "$archive" -C "$cgal" --strip-components=1 data/images/skull_2.9.inr \
        data/images/liver.inr.gz data/meshes/ChineseDragon-10kv.off data/meshes/bunny00.off
    else
      say "WARNING: $archive missing (Debian package libcgal-demo)"
    fi
  fi
}

# Ninja rather than Makefiles: it compiles the units of a target while the targets it links against
# are still being built, so neither core waits at the end of a library for its slowest unit (on 2
# cores the OpenVDB units take minutes under the sanitizers). A folder configured before keeps its
# generator (CMake refuses to change it).
PBVO_GENERATOR=Ninja

# Debian's interpreter, which has Debian's NumPy, pybind11 and pytest (the first python3 on PATH
# may be another).
PBVO_PYTHON=/usr/bin/python3

# configure_build [CMAKE-OPTION...]: configures $BUILD_DIR once (Release), again when options are
# given or the interpreter changed.
configure_build() {
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    say "configuring $BUILD_DIR (Release)"
    cmake -S "$PBVO_ROOT" -B "$BUILD_DIR" -G "$PBVO_GENERATOR" -DCMAKE_BUILD_TYPE=Release \
      -DPython_EXECUTABLE="$PBVO_PYTHON" "$@" >/dev/null
  elif [ $# -gt 0 ] || ! grep -q "^Python_EXECUTABLE:.*=$PBVO_PYTHON\$" "$BUILD_DIR/CMakeCache.txt"; then
    # options may have changed
    cmake -S "$PBVO_ROOT" -B "$BUILD_DIR" -DPython_EXECUTABLE="$PBVO_PYTHON" "$@" >/dev/null
  fi
}

# ensure_build [CMAKE-OPTION...]: configures, then builds every target incrementally.
ensure_build() {
  configure_build "$@"
  say "building with $JOBS jobs"
  cmake --build "$BUILD_DIR" -j "$JOBS"
}
