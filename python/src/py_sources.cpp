#include "py_sources.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

namespace py = pybind11;
using brickfmt::Status;

namespace brickpy {
namespace {

template <std::size_t N>
void copy_scalars(std::byte* dst, const std::byte* src, std::uint64_t n, std::int64_t stride) {
  for (std::uint64_t i = 0; i < n; ++i) std::memcpy(dst + i * N, src + static_cast<std::int64_t>(i) * stride, N);
}

void copy_strided(std::byte* dst, const std::byte* src, std::uint64_t n, std::int64_t stride, std::size_t size) {
  switch (size) {
    case 1:
      return copy_scalars<1>(dst, src, n, stride);
    case 2:
      return copy_scalars<2>(dst, src, n, stride);
    case 4:
      return copy_scalars<4>(dst, src, n, stride);
    default:
      return copy_scalars<8>(dst, src, n, stride);
  }
}

void swap_bytes(std::byte* p, std::size_t bytes, std::size_t size) {
  for (std::size_t i = 0; i + size <= bytes; i += size) std::reverse(p + i, p + i + size);
}

}  // namespace

ArraySource::ArraySource(py::array array, brickfmt::VolumeDesc desc, bool swapped, bool drop_pages)
    : array_(std::move(array)), desc_(std::move(desc)), swapped_(swapped), drop_pages_(drop_pages) {
  base_ = static_cast<const std::byte*>(array_.data());
  for (py::ssize_t a = 0; a < array_.ndim(); ++a) strides_[a] = array_.strides(a);
  if (array_.ndim() == 3) strides_[3] = static_cast<std::int64_t>(array_.itemsize());
}

void ArraySource::copy_plane(std::uint64_t z, std::byte* out) const {
  const std::size_t scalar = brickfmt::voxel_type_size(desc_.type);
  const std::uint64_t nx = desc_.dims[0], ny = desc_.dims[1], nc = desc_.components;
  const auto vb = static_cast<std::int64_t>(desc_.voxel_bytes());
  const std::byte* plane = base_ + static_cast<std::int64_t>(z) * strides_[0];
  const bool voxel_dense = nc == 1 || strides_[3] == static_cast<std::int64_t>(scalar);
  const bool row_dense = voxel_dense && (nx == 1 || strides_[2] == vb);
  const std::uint64_t row = nx * desc_.voxel_bytes();
  if (row_dense && (ny == 1 || strides_[1] == static_cast<std::int64_t>(row))) {
    std::memcpy(out, plane, row * ny);  // C order: the plane is one run
  } else if (row_dense) {
    for (std::uint64_t y = 0; y < ny; ++y)
      std::memcpy(out + y * row, plane + static_cast<std::int64_t>(y) * strides_[1], row);
  } else if (voxel_dense) {
    for (std::uint64_t y = 0; y < ny; ++y)
      for (std::uint64_t x = 0; x < nx; ++x)
        std::memcpy(out + (y * nx + x) * desc_.voxel_bytes(),
                    plane + static_cast<std::int64_t>(y) * strides_[1] + static_cast<std::int64_t>(x) * strides_[2],
                    desc_.voxel_bytes());
  } else {
    for (std::uint64_t y = 0; y < ny; ++y)
      for (std::uint64_t x = 0; x < nx; ++x)
        copy_strided(out + (y * nx + x) * desc_.voxel_bytes(),
                     plane + static_cast<std::int64_t>(y) * strides_[1] + static_cast<std::int64_t>(x) * strides_[2],
                     nc, strides_[3], scalar);
  }
  if (swapped_) swap_bytes(out, row * ny, scalar);
}

// The pages of a shared file mapping go back to the page cache (they stay in the
// file); without this, reading a memmap larger than the budget would keep all of
// it resident in this process.
void ArraySource::drop_plane_pages(std::uint64_t z) const {
  const std::int64_t extents[4] = {1, static_cast<std::int64_t>(desc_.dims[1]),
                                   static_cast<std::int64_t>(desc_.dims[0]),
                                   static_cast<std::int64_t>(desc_.components)};
  std::int64_t lo = static_cast<std::int64_t>(z) * strides_[0], hi = lo;
  for (int a = 1; a < 4; ++a) {
    const std::int64_t reach = (extents[a] - 1) * strides_[a];
    (reach < 0 ? lo : hi) += reach;
  }
  hi += static_cast<std::int64_t>(brickfmt::voxel_type_size(desc_.type));
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto first = reinterpret_cast<std::uintptr_t>(base_ + lo) / page * page;
  const auto last = (reinterpret_cast<std::uintptr_t>(base_ + hi) + page - 1) / page * page;
  ::madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);  // advice: a failure costs only memory
}

Status ArraySource::read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) {
  const std::uint64_t plane = desc_.dims[0] * desc_.dims[1] * desc_.voxel_bytes();
  if (z0 + nz > desc_.dims[2] || out.size() != plane * nz) return brickfmt::internal_error("bad slab request");
  for (std::uint64_t z = z0; z < z0 + nz; ++z) {
    copy_plane(z, out.data() + (z - z0) * plane);
    if (drop_pages_) drop_plane_pages(z);
  }
  return Status::ok();
}

ObjectSource::ObjectSource(py::object object, brickfmt::VolumeDesc desc, py::dtype dtype, std::uint64_t block,
                           PendingError* pending)
    : object_(std::move(object)),
      desc_(std::move(desc)),
      dtype_(std::move(dtype)),
      block_slices_(std::max<std::uint64_t>(block, 1)),
      pending_(pending) {}

Status ObjectSource::fetch_block(std::uint64_t z) {
  const std::uint64_t nz = std::min(block_slices_, desc_.dims[2] - z);
  block_ = py::array();  // the previous block goes first: at most one is held
  py::object part = object_[py::slice(static_cast<py::ssize_t>(z), static_cast<py::ssize_t>(z + nz), 1)];
  py::array a = py::module_::import("numpy").attr("ascontiguousarray")(part, dtype_);
  std::vector<py::ssize_t> want{static_cast<py::ssize_t>(nz), static_cast<py::ssize_t>(desc_.dims[1]),
                                static_cast<py::ssize_t>(desc_.dims[0])};
  if (desc_.components > 1) want.push_back(desc_.components);
  std::vector<py::ssize_t> got(a.shape(), a.shape() + a.ndim());
  if (got != want) {
    std::string g;
    for (auto n : got) g += (g.empty() ? "" : ", ") + std::to_string(n);
    return brickfmt::corrupt("source[" + std::to_string(z) + ":" + std::to_string(z + nz) + "] has shape (" + g +
                             "), not the " + std::to_string(nz) + " slices its shape promises");
  }
  block_ = std::move(a);
  block_z0_ = z;
  block_nz_ = nz;
  return Status::ok();
}

Status ObjectSource::read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) {
  const std::uint64_t plane = desc_.dims[0] * desc_.dims[1] * desc_.voxel_bytes();
  if (z0 + nz > desc_.dims[2] || out.size() != plane * nz) return brickfmt::internal_error("bad slab request");
  py::gil_scoped_acquire gil;
  try {
    for (std::uint64_t z = z0; z < z0 + nz; ++z) {
      if (block_nz_ == 0 || z < block_z0_ || z >= block_z0_ + block_nz_) {
        if (Status s = fetch_block(z); !s) return s;
      }
      std::memcpy(out.data() + (z - z0) * plane, static_cast<const std::byte*>(block_.data()) + (z - block_z0_) * plane,
                  plane);
    }
    if (z0 + nz == desc_.dims[2]) block_ = py::array();  // done: let the last block go
  } catch (py::error_already_set& e) {
    pending_->error = std::move(e);
    return brickfmt::cancelled("reading slice " + std::to_string(z0) + " from the source raised " +
                               std::string(py::str(pending_->error->type().attr("__name__"))));
  } catch (const std::exception& e) {  // a pybind11 cast of what the source gave
    return brickfmt::invalid_argument("reading slice " + std::to_string(z0) + " from the source: " + e.what());
  }
  return Status::ok();
}

}  // namespace brickpy
