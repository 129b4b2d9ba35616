#include "py_dtype.hpp"

#include <cstdint>

#include "brickfmt/voxel_dispatch.hpp"

namespace py = pybind11;

namespace brickpy {

py::dtype dtype_of(brickfmt::VoxelType t) {
  return brickfmt::visit_voxel_type(t, [](auto tag) { return py::dtype::of<decltype(tag)>(); });
}

std::optional<brickfmt::VoxelType> voxel_type_of(const py::dtype& d, bool* swapped) {
  using brickfmt::VoxelType;
  const char kind = d.kind();
  const auto size = static_cast<std::size_t>(d.itemsize());
  const char order = d.byteorder();  // '=', '<', '>' or '|' (not applicable)
  *swapped = order == '>' && size > 1;
  if (d.has_fields() || !d.attr("subdtype").is_none()) return std::nullopt;  // structured and sub-array dtypes
  if (kind == 'u' || kind == 'i') {
    const bool s = kind == 'i';
    switch (size) {
      case 1:
        return s ? VoxelType::kI8 : VoxelType::kU8;
      case 2:
        return s ? VoxelType::kI16 : VoxelType::kU16;
      case 4:
        return s ? VoxelType::kI32 : VoxelType::kU32;
      case 8:
        return s ? VoxelType::kI64 : VoxelType::kU64;
      default:
        return std::nullopt;
    }
  }
  if (kind == 'f' && size == 4) return VoxelType::kF32;
  if (kind == 'f' && size == 8) return VoxelType::kF64;
  return std::nullopt;
}

py::array new_volume_array(brickfmt::VoxelType t, std::uint32_t components, const brickfmt::Vec3u& count) {
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(count[2]), static_cast<py::ssize_t>(count[1]),
                                 static_cast<py::ssize_t>(count[0])};
  if (components > 1) shape.push_back(components);
  return py::array(dtype_of(t), shape);
}

}  // namespace brickpy
