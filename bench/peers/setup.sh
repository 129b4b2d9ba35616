#!/usr/bin/env bash
# Installs what the peer comparison (bench/peers/run.sh) needs, from Debian 12
# packages. Idempotent, non-interactive; needs root (or sudo) only when something
# is missing. Not part of scripts/setup.sh: CI does not run the peers.
set -euo pipefail

packages=(
  time lz4 zstd                          # /usr/bin/time -v and the plain codecs
  python3-numpy                          # pyramids for the Python peers
  python3-h5py hdf5-tools                # h5py writer, h5repack, h5dump, h5ls
  hdf5-filter-plugin                     # HDF5 filter plugins: LZ4 (id 32004), BZip2, Bitshuffle
  hdf5-filter-plugin-blosc-serial        # HDF5 filter plugin: Blosc (id 32001)
  python3-zarr python3-numcodecs         # zarr v2 + numcodecs (Blosc/LZ4/Zstd)
  netcdf-bin                             # nccopy, ncdump (netCDF-4 = HDF5 with deflate)
  python3-netcdf4                        # writes the netCDF-4 input that nccopy rechunks
  libopenvdb-tools python3-openvdb       # vdb_lod, vdb_print; pyopenvdb turns a dense grid into a .vdb
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "peers/setup: all ${#packages[@]} packages present"
  exit 0
fi
echo "peers/setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
