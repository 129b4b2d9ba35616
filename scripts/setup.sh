#!/usr/bin/env bash
# Installs every build and test dependency from Debian packages. Idempotent,
# non-interactive; needs root (or sudo) only when something is missing.
set -euo pipefail
"$(dirname "$0")/setup_node.sh"   # Node.js, npm and web/reader's locked npm packages

packages=(
  build-essential cmake ninja-build pkg-config git clang-format
  clang libclang-rt-14-dev                                # libFuzzer + sanitizer runtimes: scripts/fuzz.sh (build-fuzz)
  liblz4-dev libzstd-dev libbz2-dev zlib1g-dev libxxhash-dev libzfp-dev
  libtbb-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libgmp-dev libmpfr-dev                               # exact rationals and correct rounding: the float-mean references
  lz4 zstd time
  teem-apps python3-nibabel mricron-data   # other software's writers and real MRI data, for the tests
  libnetcdf-dev libhdf5-dev libopenimageio-dev          # netCDF, HDF5 and image-stack importers
  netcdf-bin hdf5-tools openimageio-tools              # their own tools (ncgen, h5import, oiiotool), for the tests
  fonts-dejavu-core                                    # the font brick-bench labels its charts with
  libgdcm-dev libgdcm-tools python3-pydicom dcmtk   # DICOM importer; gdcmconv/gdcmraw, dcmdrle and pydicom's real DICOM files, for the tests
  libmicrohttpd-dev                                 # brick-serve's HTTP/1.1 server
  gfortran                                          # the streaming writer's Fortran module, tested from Fortran
  python3-numpy python3-zarr python3-fsspec python3-aiohttp   # the web views read by zarr-python (over HTTP) in the tests
  chromium-headless-shell chromium                  # real browsers for web/reader's and web/viewer's tests (software WebGL, no GPU); the tests drive the headless shell
  python3-dev pybind11-dev python3-pytest           # the Python module (python/; numpy above) and its tests
  python3-dask python3-h5py                         # to_dask(), and array-likes convert() is tested on (zarr above)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
