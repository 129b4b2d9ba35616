// The independent .brick reader, part 2 (part 1: spec_reader_format.hpp): keys, NaN and
// values (§9), the level schedule (§6), curves (§11), downsampling (§10), and helpers over
// whole levels.
#pragma once

#include "spec_reader_format.hpp"

namespace {  // everything here has internal linkage
namespace specreader {
// ---- §9 keys, NaN, values ---------------------------------------------------------------
u64 load_bits(const u8* p, u64 s) {
  u64 v = 0;
  std::memcpy(&v, p, s);
  return v;
}
u64 order_key(u64 bits, int type) {
  const int w = 8 * kScalarSize[type];
  const u64 sign = u64{1} << (w - 1);
  const u64 mask = w == 64 ? ~u64{0} : (u64{1} << w) - 1;
  if (type_is_float(type)) return (bits & sign) ? (~bits & mask) : (bits | sign);
  if (type_is_signed(type)) return bits ^ sign;
  return bits;
}
bool is_nan(u64 bits, int type) {
  if (type == 8) return (bits & 0x7F800000u) == 0x7F800000u && (bits & 0x007FFFFFu) != 0;
  if (type == 9) return (bits & 0x7FF0000000000000ull) == 0x7FF0000000000000ull && (bits & 0x000FFFFFFFFFFFFFull) != 0;
  return false;
}
double float_value(u64 bits, int type) {
  if (type == 8) return static_cast<double>(std::bit_cast<float>(static_cast<u32>(bits)));
  return std::bit_cast<double>(bits);
}
// Numeric "a < b" (±0 equal for floats); NaN never passed.
bool value_less(u64 a, u64 b, int type) {
  if (type_is_float(type)) return float_value(a, type) < float_value(b, type);
  return order_key(a, type) < order_key(b, type);
}
u32 histogram_bin(u64 bits, int type) {
  const int w = 8 * kScalarSize[type];
  const u64 key = order_key(bits, type);
  return static_cast<u32>(w <= 16 ? key : key >> (w - 16));
}

// ---- §6 level schedule ------------------------------------------------------------------
struct PlannedLevel {
  u64 dims[3], factors[3];
  double spacing[3], origin[3];
};
std::vector<PlannedLevel> plan_schedule(const Header& h) {
  std::vector<PlannedLevel> out;
  PlannedLevel lv{};
  for (int a = 0; a < 3; ++a) {
    lv.dims[a] = h.dims[a];
    lv.factors[a] = 1;
    lv.spacing[a] = h.spacing[a];
    lv.origin[a] = h.origin[a];
  }
  out.push_back(lv);
  auto bricks = [&](const PlannedLevel& l) {
    return ceil_div(l.dims[0], h.inner[0]) * ceil_div(l.dims[1], h.inner[1]) * ceil_div(l.dims[2], h.inner[2]);
  };
  while (bricks(lv) > 1 && out.size() < 192) {
    double finest = INFINITY;
    for (int a = 0; a < 3; ++a)
      if (lv.dims[a] > 1 && lv.spacing[a] < finest) finest = lv.spacing[a];
    const double limit = (finest * std::sqrt(2.0)) * (1.0 + 1e-9);
    bool halve[3];
    for (int a = 0; a < 3; ++a) halve[a] = lv.dims[a] > 1 && lv.spacing[a] <= limit;
    for (int a = 0; a < 3; ++a) {
      if (!halve[a]) continue;
      lv.dims[a] = ceil_div(lv.dims[a], 2);
      lv.factors[a] *= 2;
      lv.spacing[a] = h.spacing[a] * static_cast<double>(lv.factors[a]);
      lv.origin[a] = h.origin[a] + (h.spacing[a] * (static_cast<double>(lv.factors[a]) - 1.0)) / 2.0;
    }
    out.push_back(lv);
  }
  return out;
}

// ---- §11 curves -------------------------------------------------------------------------
using Grid = std::array<u64, 3>;
std::vector<u64> scanline_order(const Grid& g) {
  std::vector<u64> o(g[0] * g[1] * g[2]);
  for (u64 i = 0; i < o.size(); ++i) o[i] = i;
  return o;
}
std::vector<u64> morton_order(const Grid& g) {
  std::vector<std::pair<u64, u64>> coded;
  for (u64 z = 0; z < g[2]; ++z)
    for (u64 y = 0; y < g[1]; ++y)
      for (u64 x = 0; x < g[0]; ++x) {
        u64 code = 0;
        for (int i = 0; i < 21; ++i) {
          code |= ((x >> i) & 1) << (3 * i);
          code |= ((y >> i) & 1) << (3 * i + 1);
          code |= ((z >> i) & 1) << (3 * i + 2);
        }
        coded.emplace_back(code, x + g[0] * (y + g[1] * z));
      }
  std::sort(coded.begin(), coded.end());
  std::vector<u64> o;
  for (const auto& [code, index] : coded) o.push_back(index);
  return o;
}
std::vector<u64> random_order(const Grid& g, u64 seed) {
  std::vector<u64> o = scanline_order(g);
  u64 state = seed;
  auto next = [&state]() {
    state += 0x9E3779B97F4A7C15ull;
    u64 z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  for (u64 i = o.size(); i-- > 1;) std::swap(o[i], o[next() % (i + 1)]);
  return o;
}

struct V3 {
  std::int64_t x, y, z;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator-(V3 a) { return {-a.x, -a.y, -a.z}; }
std::int64_t vlen(V3 v) { return std::llabs(v.x + v.y + v.z); }
std::int64_t sign_of(std::int64_t v) { return (v > 0) - (v < 0); }
V3 vsgn(V3 v) { return {sign_of(v.x), sign_of(v.y), sign_of(v.z)}; }
std::int64_t floor_div2(std::int64_t v) { return (v >= 0) ? v / 2 : -((-v + 1) / 2); }
V3 vhalf(V3 v) { return {floor_div2(v.x), floor_div2(v.y), floor_div2(v.z)}; }

// The §11.3 recursion, literally.
void gilbert(V3 p, V3 a, V3 b, V3 c, std::vector<V3>& out) {
  const std::int64_t w = vlen(a), h = vlen(b), d = vlen(c);
  if (w == 0 || h == 0 || d == 0) return;
  const V3 da = vsgn(a), db = vsgn(b), dc = vsgn(c);
  auto row = [&](V3 step, std::int64_t n) {
    V3 q = p;
    for (std::int64_t i = 0; i < n; ++i, q = q + step) out.push_back(q);
  };
  if (h == 1 && d == 1) return row(da, w);
  if (w == 1 && d == 1) return row(db, h);
  if (w == 1 && h == 1) return row(dc, d);
  V3 a2 = vhalf(a), b2 = vhalf(b), c2 = vhalf(c);
  if (vlen(a2) % 2 != 0 && w > 2) a2 = a2 + da;
  if (vlen(b2) % 2 != 0 && h > 2) b2 = b2 + db;
  if (vlen(c2) % 2 != 0 && d > 2) c2 = c2 + dc;
  if (2 * w > 3 * h && 2 * w > 3 * d) {
    gilbert(p, a2, b, c, out);
    gilbert(p + a2, a - a2, b, c, out);
  } else if (3 * h > 4 * d) {
    gilbert(p, b2, c, a2, out);
    gilbert(p + b2, a, b - b2, c, out);
    gilbert(p + (a - da) + (b2 - db), -b2, c, -(a - a2), out);
  } else if (3 * d > 4 * h) {
    gilbert(p, c2, a2, b, out);
    gilbert(p + c2, a, b, c - c2, out);
    gilbert(p + (a - da) + (c2 - dc), -c2, -(a - a2), b, out);
  } else {
    gilbert(p, b2, c2, a2, out);
    gilbert(p + b2, c, a2, b - b2, out);
    gilbert(p + (b2 - db) + (c - dc), a, -b2, -(c - c2), out);
    gilbert(p + (a - da) + b2 + (c - dc), -c, -(a - a2), b - b2, out);
    gilbert(p + (a - da) + (b2 - db), -b2, c2, -(a - a2), out);
  }
}
std::vector<u64> hilbert_order(const Grid& g) {
  const auto gx = static_cast<std::int64_t>(g[0]), gy = static_cast<std::int64_t>(g[1]),
             gz = static_cast<std::int64_t>(g[2]);
  std::vector<V3> pts;
  if (gx >= gy && gx >= gz) {
    gilbert({0, 0, 0}, {gx, 0, 0}, {0, gy, 0}, {0, 0, gz}, pts);
  } else if (gy >= gx && gy >= gz) {
    gilbert({0, 0, 0}, {0, gy, 0}, {gx, 0, 0}, {0, 0, gz}, pts);
  } else {
    gilbert({0, 0, 0}, {0, 0, gz}, {gx, 0, 0}, {0, gy, 0}, pts);
  }
  std::vector<u64> o;
  for (const V3& q : pts)
    o.push_back(static_cast<u64>(q.x) + g[0] * (static_cast<u64>(q.y) + g[1] * static_cast<u64>(q.z)));
  return o;
}
std::vector<u64> curve_order(int layout, const Grid& g, u64 seed) {
  switch (layout) {
    case 0:
      return scanline_order(g);
    case 1:
      return morton_order(g);
    case 2:
      return hilbert_order(g);
    default:
      return random_order(g, seed);
  }
}

// ---- §10 downsampling -------------------------------------------------------------------
// Children of coarse voxel (x,y,z) of level k+1 in level k, in child order (x fastest).
std::vector<u64> children(const Level& fine, const Level& coarse, u64 x, u64 y, u64 z) {
  std::vector<u64> xs, ys, zs;
  auto axis = [&](int a, u64 c, std::vector<u64>& out) {
    if (coarse.factors[a] == fine.factors[a]) {
      out.push_back(c);
    } else {
      out.push_back(2 * c);
      if (2 * c + 1 < fine.dims[a]) out.push_back(2 * c + 1);
    }
  };
  axis(0, x, xs);
  axis(1, y, ys);
  axis(2, z, zs);
  std::vector<u64> out;
  for (u64 cz : zs)
    for (u64 cy : ys)
      for (u64 cx : xs) out.push_back(cx + fine.dims[0] * (cy + fine.dims[1] * cz));
  return out;
}

// §10.2 for one component: `bits` are the children's scalars in child order.
u64 reduce(int filter, const std::vector<u64>& bits, int type) {
  if (filter == 5) return bits[0];
  std::vector<std::pair<u64, u64>> kv;  // (key, bits)
  for (u64 b : bits)
    if (!is_nan(b, type)) kv.emplace_back(order_key(b, type), b);
  if (kv.empty()) return bits[0];
  std::sort(kv.begin(), kv.end());
  if (filter == 2) return kv.front().second;
  if (filter == 3) return kv.back().second;
  if (filter == 1) return kv[(kv.size() - 1) / 2].second;
  // mode: most frequent key, ties to the smallest
  std::size_t best = 0, best_run = 0;
  for (std::size_t i = 0; i < kv.size();) {
    std::size_t j = i;
    while (j < kv.size() && kv[j].first == kv[i].first) ++j;
    if (j - i > best_run) {
      best_run = j - i;
      best = i;
    }
    i = j;
  }
  return kv[best].second;
}

i128 int_value(u64 bits, int type) {
  const int w = 8 * kScalarSize[type];
  if (type_is_signed(type)) {
    const int shift = 64 - w;
    return static_cast<i128>(static_cast<std::int64_t>(bits << shift) >> shift);
  }
  return static_cast<i128>(bits);
}
u64 int_bits(i128 v, int type) {
  const int w = 8 * kScalarSize[type];
  const u64 mask = w == 64 ? ~u64{0} : (u64{1} << w) - 1;
  return static_cast<u64>(v) & mask;
}
// §10.1 integers: the exact footprint mean, ties to even.
i128 round_half_even(i128 sum, i128 n) {
  i128 q = sum / n, r = sum % n;
  if (r < 0) {
    q -= 1;
    r += n;
  }
  if (2 * r > n || (2 * r == n && (q & 1) != 0)) q += 1;
  return q;
}

// ---- helpers over whole levels -----------------------------------------------------------
// Each level's voxels (dims product × voxel bytes), assembled from the decoded inner boxes.
using LevelData = std::vector<Bytes>;

u64 scalar_at(const File& f, const Bytes& level, u64 voxel, u32 comp) {
  return load_bits(level.data() + voxel * f.voxel_bytes() + comp * f.scalar(), f.scalar());
}

// §10.1 floats: the correctly rounded (to nearest, ties to even) mean of the level-0
// footprint's values, specials by §10.3 — in exact rational arithmetic (GMP, rounded by MPFR:
// support/exact_mean_reference.hpp), straight from the footprint, no cascade.
template <class F>
Bytes expected_float_mean(const File& f, const Bytes& level0, std::size_t k) {
  const u64 s = f.scalar();
  const u32 C = f.h.comps;
  const Level& l0 = f.levels[0];
  const Level& lv = f.levels[k];
  Bytes out(lv.voxels() * f.voxel_bytes());
  for (u64 z = 0; z < lv.dims[2]; ++z)
    for (u64 y = 0; y < lv.dims[1]; ++y)
      for (u64 x = 0; x < lv.dims[0]; ++x)
        for (u32 c = 0; c < C; ++c) {
          brickfmt::testing::ReferenceMean<F> mean;
          for (u64 zz = z * lv.factors[2]; zz < std::min((z + 1) * lv.factors[2], l0.dims[2]); ++zz)
            for (u64 yy = y * lv.factors[1]; yy < std::min((y + 1) * lv.factors[1], l0.dims[1]); ++yy)
              for (u64 xx = x * lv.factors[0]; xx < std::min((x + 1) * lv.factors[0], l0.dims[0]); ++xx) {
                const u64 b = load_bits(level0.data() + ((xx + l0.dims[0] * (yy + l0.dims[1] * zz)) * C + c) * s, s);
                if constexpr (sizeof(F) == 4)
                  mean.add(std::bit_cast<float>(static_cast<u32>(b)));
                else
                  mean.add(std::bit_cast<double>(b));
              }
          const F r = mean.mean();
          std::memcpy(out.data() + (x + lv.dims[0] * (y + lv.dims[1] * z)) * f.voxel_bytes() + c * s, &r, s);
        }
  return out;
}

Bytes expected_level(const File& f, const LevelData& data, std::size_t k) {
  const int type = f.h.type;
  const u32 C = f.h.comps;
  const u64 s = f.scalar();
  const Level& lv = f.levels[k];
  if (f.h.downsample == 0 && type == 8) return expected_float_mean<float>(f, data[0], k);
  if (f.h.downsample == 0 && type == 9) return expected_float_mean<double>(f, data[0], k);
  Bytes out(lv.voxels() * f.voxel_bytes());
  for (u64 z = 0; z < lv.dims[2]; ++z)
    for (u64 y = 0; y < lv.dims[1]; ++y)
      for (u64 x = 0; x < lv.dims[0]; ++x) {
        const u64 v = x + lv.dims[0] * (y + lv.dims[1] * z);
        for (u32 c = 0; c < C; ++c) {
          u64 result = 0;
          if (f.h.downsample == 0) {  // integers: exact mean over the level-0 footprint
            i128 sum = 0, count = 0;
            const Level& l0 = f.levels[0];
            for (u64 zz = z * lv.factors[2]; zz < std::min((z + 1) * lv.factors[2], l0.dims[2]); ++zz)
              for (u64 yy = y * lv.factors[1]; yy < std::min((y + 1) * lv.factors[1], l0.dims[1]); ++yy)
                for (u64 xx = x * lv.factors[0]; xx < std::min((x + 1) * lv.factors[0], l0.dims[0]); ++xx) {
                  sum += int_value(scalar_at(f, data[0], xx + l0.dims[0] * (yy + l0.dims[1] * zz), c), type);
                  ++count;
                }
            result = int_bits(round_half_even(sum, count), type);
          } else {
            std::vector<u64> bits;
            for (u64 child : children(f.levels[k - 1], lv, x, y, z))
              bits.push_back(scalar_at(f, data[k - 1], child, c));
            result = reduce(f.h.downsample, bits, type);
          }
          std::memcpy(out.data() + v * f.voxel_bytes() + c * s, &result, s);
        }
      }
  return out;
}

}  // namespace specreader
}  // namespace
