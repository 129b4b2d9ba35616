#include "brickfmt/types.hpp"
#include "brickfmt/status.hpp"

namespace brickfmt {
namespace {
struct TypeInfo {
  const char* name;
  const char* short_name;
  std::size_t size;
  bool is_float;
  bool is_signed;
};
constexpr TypeInfo kTypes[kVoxelTypeCount] = {
    {"uint8", "u8", 1, false, false},   {"int8", "i8", 1, false, true},     {"uint16", "u16", 2, false, false},
    {"int16", "i16", 2, false, true},   {"uint32", "u32", 4, false, false}, {"int32", "i32", 4, false, true},
    {"uint64", "u64", 8, false, false}, {"int64", "i64", 8, false, true},   {"float32", "f32", 4, true, true},
    {"float64", "f64", 8, true, true},
};
const TypeInfo& info(VoxelType t) { return kTypes[static_cast<int>(t)]; }
}  // namespace

std::size_t voxel_type_size(VoxelType t) { return info(t).size; }
bool voxel_type_is_float(VoxelType t) { return info(t).is_float; }
bool voxel_type_is_signed(VoxelType t) { return info(t).is_signed; }
const char* voxel_type_name(VoxelType t) { return info(t).name; }

std::optional<VoxelType> parse_voxel_type(std::string_view name) {
  for (int i = 0; i < kVoxelTypeCount; ++i) {
    if (name == kTypes[i].name || name == kTypes[i].short_name) return static_cast<VoxelType>(i);
  }
  if (name == "float") return VoxelType::kF32;
  if (name == "double") return VoxelType::kF64;
  return std::nullopt;
}

bool voxel_type_from_id(std::uint8_t id, VoxelType* out) {
  if (id >= kVoxelTypeCount) return false;
  *out = static_cast<VoxelType>(id);
  return true;
}

void set_metadata(Metadata& m, std::string key, std::string value) {
  for (auto& kv : m) {
    if (kv.first == key) {
      kv.second = std::move(value);
      return;
    }
  }
  m.emplace_back(std::move(key), std::move(value));
}

const std::string* find_metadata(const Metadata& m, std::string_view key) {
  for (const auto& kv : m) {
    if (kv.first == key) return &kv.second;
  }
  return nullptr;
}

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk:
      return "ok";
    case ErrorCode::kInvalidArgument:
      return "invalid argument";
    case ErrorCode::kIo:
      return "I/O error";
    case ErrorCode::kCorrupt:
      return "corrupt data";
    case ErrorCode::kUnsupported:
      return "unsupported";
    case ErrorCode::kOutOfMemory:
      return "out of memory";
    case ErrorCode::kCancelled:
      return "cancelled";
    case ErrorCode::kInternal:
      return "internal error";
  }
  return "unknown error";
}

}  // namespace brickfmt
