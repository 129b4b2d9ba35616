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

#include <cstdint>
#include <type_traits>
#include <utility>

#include "brickfmt/types.hpp"

namespace brickfmt {

// The C++ type of one component of voxel type `t`:
// kU8 uint8_t, kI8 int8_t, kU16 uint16_t, kI16 int16_t, kU32 uint32_t, kI32 int32_t,
// kU64 uint64_t, kI64 int64_t, kF32 float, kF64 double.
template <VoxelType t>
struct VoxelScalar;
template <>
struct VoxelScalar<VoxelType::kU8> {
  using type = std::uint8_t;
};
template <>
struct VoxelScalar<VoxelType::kI8> {
  using type = std::int8_t;
};
template <>
struct VoxelScalar<VoxelType::kU16> {
  using type = std::uint16_t;
};
template <>
struct VoxelScalar<VoxelType::kI16> {
  using type = std::int16_t;
};
template <>
struct VoxelScalar<VoxelType::kU32> {
  using type = std::uint32_t;
};
template <>
struct VoxelScalar<VoxelType::kI32> {
  using type = std::int32_t;
};
template <>
struct VoxelScalar<VoxelType::kU64> {
  using type = std::uint64_t;
};
template <>
struct VoxelScalar<VoxelType::kI64> {
  using type = std::int64_t;
};
template <>
struct VoxelScalar<VoxelType::kF32> {
  using type = float;
};
template <>
struct VoxelScalar<VoxelType::kF64> {
  using type = double;
};
template <VoxelType t>
using voxel_scalar_t = typename VoxelScalar<t>::type;

// The VoxelType whose component is `T` (one of the ten types above; anything
// else does not compile).
template <class T>
constexpr VoxelType voxel_type_of() {
  using U = std::remove_cv_t<T>;
  if constexpr (std::is_same_v<U, std::uint8_t>)
    return VoxelType::kU8;
  else if constexpr (std::is_same_v<U, std::int8_t>)
    return VoxelType::kI8;
  else if constexpr (std::is_same_v<U, std::uint16_t>)
    return VoxelType::kU16;
  else if constexpr (std::is_same_v<U, std::int16_t>)
    return VoxelType::kI16;
  else if constexpr (std::is_same_v<U, std::uint32_t>)
    return VoxelType::kU32;
  else if constexpr (std::is_same_v<U, std::int32_t>)
    return VoxelType::kI32;
  else if constexpr (std::is_same_v<U, std::uint64_t>)
    return VoxelType::kU64;
  else if constexpr (std::is_same_v<U, std::int64_t>)
    return VoxelType::kI64;
  else if constexpr (std::is_same_v<U, float>)
    return VoxelType::kF32;
  else {
    static_assert(std::is_same_v<U, double>, "not the component type of a brickfmt::VoxelType");
    return VoxelType::kF64;
  }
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
