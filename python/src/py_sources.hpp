// What brickfmt.convert() reads from, as SlabSources for the one-pass builder:
// a numpy array of any strides and byte order (read in place, no copy of the
// array; a memory-mapped file's pages are let go as soon as they are read), and
// any object with shape, dtype and __getitem__ (zarr, h5py, dask, ...) read in
// blocks of whole slices with the GIL held only while Python code runs.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <optional>

#include "brickfmt/slab_source.hpp"

namespace brickpy {

// A Python exception raised inside a build (by a source or the progress callback),
// kept until build_file has returned and cleaned up, then raised again.
struct PendingError {
  std::optional<pybind11::error_already_set> error;
  void raise_if_set() {
    if (error) throw *error;
  }
};

class ArraySource final : public brickfmt::SlabSource {
 public:
  // `array` has shape (z, y, x) or (z, y, x, c) matching `desc`; `swapped`: its
  // scalars are big-endian; `drop_pages`: it is a shared file mapping whose pages
  // may be dropped from this process after they are read (np.memmap modes r, r+, w+).
  ArraySource(pybind11::array array, brickfmt::VolumeDesc desc, bool swapped, bool drop_pages);
  const brickfmt::VolumeDesc& describe() const override { return desc_; }
  brickfmt::Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override;

 private:
  void copy_plane(std::uint64_t z, std::byte* out) const;
  void drop_plane_pages(std::uint64_t z) const;

  pybind11::array array_;  // holds the buffer for the source's lifetime
  brickfmt::VolumeDesc desc_;
  const std::byte* base_ = nullptr;
  std::array<std::int64_t, 4> strides_{};  // bytes along z, y, x, c
  bool swapped_ = false;
  bool drop_pages_ = false;
};

class ObjectSource final : public brickfmt::SlabSource {
 public:
  // `object[z0:z1]` must give (z1 − z0, y, x[, c]) values convertible to `dtype`;
  // it is asked for `block` slices at a time (the last block may be shorter).
  ObjectSource(pybind11::object object, brickfmt::VolumeDesc desc, pybind11::dtype dtype, std::uint64_t block,
               PendingError* pending);
  const brickfmt::VolumeDesc& describe() const override { return desc_; }
  brickfmt::Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override;

 private:
  brickfmt::Status fetch_block(std::uint64_t z);

  pybind11::object object_;
  brickfmt::VolumeDesc desc_;
  pybind11::dtype dtype_;
  std::uint64_t block_slices_;
  PendingError* pending_;
  pybind11::array block_;  // slices [block_z0_, block_z0_ + block_nz_)
  std::uint64_t block_z0_ = 0, block_nz_ = 0;
};

}  // namespace brickpy
