// brickfmt/voxel_dispatch.hpp: each VoxelType visits the C++ type of its
// component, the type maps back, and results (values and references) pass through.
#include "brickfmt/voxel_dispatch.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <type_traits>

namespace {

using brickfmt::VoxelType;

constexpr VoxelType kAll[] = {VoxelType::kU8,  VoxelType::kI8,  VoxelType::kU16, VoxelType::kI16, VoxelType::kU32,
                              VoxelType::kI32, VoxelType::kU64, VoxelType::kI64, VoxelType::kF32, VoxelType::kF64};

static_assert(std::is_same_v<brickfmt::voxel_scalar_t<VoxelType::kI16>, std::int16_t>);
static_assert(std::is_same_v<brickfmt::voxel_scalar_t<VoxelType::kF64>, double>);
static_assert(brickfmt::voxel_type_of<std::uint64_t>() == VoxelType::kU64);
static_assert(brickfmt::voxel_type_of<const float>() == VoxelType::kF32);

TEST(VoxelDispatch, EachTypeVisitsItsComponentType) {
  for (VoxelType t : kAll) {
    SCOPED_TRACE(brickfmt::voxel_type_name(t));
    const VoxelType back =
        brickfmt::visit_voxel_type(t, [](auto tag) { return brickfmt::voxel_type_of<decltype(tag)>(); });
    EXPECT_EQ(back, t);
    brickfmt::visit_voxel_type(t, [&](auto tag) {
      using T = decltype(tag);
      EXPECT_EQ(sizeof(T), brickfmt::voxel_type_size(t));
      EXPECT_EQ(std::is_floating_point_v<T>, brickfmt::voxel_type_is_float(t));
      EXPECT_EQ(std::numeric_limits<T>::is_signed, brickfmt::voxel_type_is_signed(t));
    });
  }
}

TEST(VoxelDispatch, ReturnsWhatTheCallableReturns) {
  const std::string names = [] {
    std::string s;
    for (VoxelType t : kAll) s += brickfmt::visit_voxel_type(t, [](auto tag) { return std::to_string(sizeof(tag)); });
    return s;
  }();
  EXPECT_EQ(names, "1122448848");
  // A reference comes back as a reference, not a copy.
  int counter = 0;
  int& r = brickfmt::visit_voxel_type(VoxelType::kF32, [&](auto) -> int& { return counter; });
  r = 7;
  EXPECT_EQ(counter, 7);
}

TEST(VoxelDispatch, AnIdOutsideTheEnumerationIsTreatedAsU8) {
  const auto bad = static_cast<VoxelType>(200);
  EXPECT_EQ(brickfmt::visit_voxel_type(bad, [](auto tag) { return brickfmt::voxel_type_of<decltype(tag)>(); }),
            VoxelType::kU8);
}

}  // namespace
