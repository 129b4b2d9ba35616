// Per-type helpers used by the builder and the reader: order-preserving keys,
// NaN tests and dispatch from a runtime VoxelType to a template.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "brickfmt/types.hpp"

namespace brickfmt::detail {

// The unsigned integer of T's size: the bits of a T as one number.
template <class T>
struct UnsignedOfSize {
  static_assert(std::is_arithmetic_v<T> && (sizeof(T) == 1 || sizeof(T) == 2 || sizeof(T) == 4 || sizeof(T) == 8));
  using type = std::conditional_t<sizeof(T) == 1, std::uint8_t,
                                  std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                                     std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
};

// A key whose unsigned order is the value order: -inf < ... < -0 < +0 < ... < +inf < NaN
// (positive NaNs after +inf, negative NaNs before -inf).
template <class T>
inline typename UnsignedOfSize<T>::type order_key(T v) {
  using U = typename UnsignedOfSize<T>::type;
  constexpr U kSign = U(U(1) << (sizeof(U) * 8 - 1));
  U bits;
  std::memcpy(&bits, &v, sizeof(T));
  if constexpr (std::is_floating_point_v<T>) {
    return (bits & kSign) ? U(~bits) : U(bits | kSign);
  } else if constexpr (std::is_signed_v<T>) {
    return U(bits ^ kSign);
  } else {
    return bits;
  }
}

template <class T>
inline T from_order_key(typename UnsignedOfSize<T>::type key) {
  using U = typename UnsignedOfSize<T>::type;
  constexpr U kSign = U(U(1) << (sizeof(U) * 8 - 1));
  U bits;
  if constexpr (std::is_floating_point_v<T>) {
    bits = (key & kSign) ? U(key & ~kSign) : U(~key);
  } else if constexpr (std::is_signed_v<T>) {
    bits = U(key ^ kSign);
  } else {
    bits = key;
  }
  T v;
  std::memcpy(&v, &bits, sizeof(T));
  return v;
}

// Histogram bin: the top 16 bits of the key (all of it for 8-bit types).
template <class T>
inline std::uint32_t histogram_bin(T v) {
  constexpr int kBits = sizeof(T) * 8;
  if constexpr (kBits <= 16) {
    return order_key(v);
  } else {
    return static_cast<std::uint32_t>(order_key(v) >> (kBits - 16));
  }
}

template <class T>
inline bool is_nan(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    return std::isnan(v);
  } else {
    (void)v;
    return false;
  }
}

// Calls f(T{}) with the C++ type of `t`.
template <class F>
decltype(auto) dispatch_voxel_type(VoxelType t, F&& f) {
  switch (t) {
    case VoxelType::kU8:
      return f(std::uint8_t{});
    case VoxelType::kI8:
      return f(std::int8_t{});
    case VoxelType::kU16:
      return f(std::uint16_t{});
    case VoxelType::kI16:
      return f(std::int16_t{});
    case VoxelType::kU32:
      return f(std::uint32_t{});
    case VoxelType::kI32:
      return f(std::int32_t{});
    case VoxelType::kU64:
      return f(std::uint64_t{});
    case VoxelType::kI64:
      return f(std::int64_t{});
    case VoxelType::kF32:
      return f(float{});
    case VoxelType::kF64:
      return f(double{});
  }
  return f(std::uint8_t{});
}

}  // namespace brickfmt::detail
