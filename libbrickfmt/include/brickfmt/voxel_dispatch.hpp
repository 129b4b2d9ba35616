// From a runtime VoxelType to the C++ scalar type that holds one component of
// it, and back: the one switch over voxel types that code templated on the
// scalar type (statistics, conversions, rescaling, filters) dispatches through.
//
//   double first = brickfmt::visit_voxel_type(desc.type, [&](auto tag) {
//     using T = decltype(tag);          // std::uint16_t for VoxelType::kU16, float for kF32, ...
//     T v;
//     std::memcpy(&v, bytes.data(), sizeof v);
//     return static_cast<double>(v);
//   });
//   static_assert(brickfmt::voxel_type_of<std::int16_t>() == brickfmt::VoxelType::kI16);
//
// Header-only (templates): nothing here is exported from the shared library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <utility>

#include "brickfmt/types.hpp"

namespace brickfmt {

// The C++ types of one component of each voxel type, in the order of the
// pinned VoxelType IDs (kU8 = 0 ... kF64 = 9).
using VoxelScalars = std::tuple<std::uint8_t, std::int8_t, std::uint16_t, std::int16_t, std::uint32_t, std::int32_t,
                                std::uint64_t, std::int64_t, float, double>;
static_assert(std::tuple_size_v<VoxelScalars> == kVoxelTypeCount);

// The C++ type of one component of voxel type `t` (std::uint16_t for kU16, float for kF32, ...).
template <VoxelType t>
using voxel_scalar_t = std::tuple_element_t<static_cast<std::size_t>(t), VoxelScalars>;

// The VoxelType whose component is `T` (one of the ten types above; anything
// else does not compile).
template <class T>
constexpr VoxelType voxel_type_of() {
  using U = std::remove_cv_t<T>;
  return []<std::size_t... I>(std::index_sequence<I...>) {
    static_assert((std::is_same_v<U, std::tuple_element_t<I, VoxelScalars>> || ...),
                  "not the component type of a brickfmt::VoxelType");
    std::size_t id = 0;
    ((std::is_same_v<U, std::tuple_element_t<I, VoxelScalars>> ? (id = I, true) : false) || ...);
    return static_cast<VoxelType>(id);
  }
  (std::make_index_sequence<kVoxelTypeCount>{});
}

// Calls f(T{}) with T = voxel_scalar_t<t> and returns what f returns (every
// instantiation of f must return the same type). `t` must be one of the
// enumerators (voxel_type_from_id checks ids read from files); any other value
// is treated as kU8.
template <class F>
decltype(auto) visit_voxel_type(VoxelType t, F&& f) {
  switch (t) {
    case VoxelType::kU8:
      break;
    case VoxelType::kI8:
      return std::forward<F>(f)(std::int8_t{});
    case VoxelType::kU16:
      return std::forward<F>(f)(std::uint16_t{});
    case VoxelType::kI16:
      return std::forward<F>(f)(std::int16_t{});
    case VoxelType::kU32:
      return std::forward<F>(f)(std::uint32_t{});
    case VoxelType::kI32:
      return std::forward<F>(f)(std::int32_t{});
    case VoxelType::kU64:
      return std::forward<F>(f)(std::uint64_t{});
    case VoxelType::kI64:
      return std::forward<F>(f)(std::int64_t{});
    case VoxelType::kF32:
      return std::forward<F>(f)(float{});
    case VoxelType::kF64:
      return std::forward<F>(f)(double{});
  }
  return std::forward<F>(f)(std::uint8_t{});
}

}  // namespace brickfmt
