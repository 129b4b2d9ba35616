// The ray-guided fragment shader (dissertation §3.3, Algorithm 1; spec/RENDERING.md
// defines every step, brick-view's raycaster.cpp and ray_sampling.hpp are its CPU
// twin). One fragment per ray. Each frame a ray resumes from its saved state
// (rayResumePos/rayResumeColor), marches brick by brick at the level its
// footprint allows, skips bricks empty under the transfer function, samples
// resident bricks from the atlas, falls back to the finest coarser resident level
// where a brick is missing, reports what it lacked into the feedback target, and
// saves the state of its first miss for the next frame.
//
// Values are in transfer-function table units (voxel_upload.js): u in [0, 4095]
// spans the table; the shader never sees the data's own units.
//
// Outputs: 0 ray state A (DVR: premultiplied RGBA; MIP: x = maximum; isosurface:
// x = previous sample, y = its t, w = 1 once hit), 1 ray state B (t_base, i, level,
// status: 0 new, 1 marching, 2 done, 3 outside), 2 the displayed colour, 3 feedback
// (first missing brick, another missing brick, first and last brick sampled; brick
// ids + 1, 0 for none; 0xffffffff in x: unfinished without a miss).

// One program per sampler type, mode and shading (#defines): SwiftShader compiles
// a shader when it is first drawn, and one program holding every path took two
// minutes to compile on 2 cores; the variants take seconds.
export const MARCH_FRAGMENT = (sampler, mode, shading) => `#version 300 es
#define MODE ${mode}
#define SHADING ${shading ? 1 : 0}
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp usampler2D;
precision highp isampler2D;
precision highp ${sampler};

uniform ${sampler} uAtlas;     // the brick pool: slots of (inner + 2 ghost)^3 voxels
uniform usampler2D uPageTable; // per brick of every level: slot + 1 (0: not resident), u(min), u(max), flags
uniform sampler2D uLevelF;     // per level, 3 texels: origin+step, spacing+ratio, 1/spacing+end t
uniform isampler2D uLevelI;    // per level, 2 texels: dims+page-table base, brick grid
uniform sampler2D uThresholds; // LevelSelector thresholds, one per level
uniform sampler2D uTF;         // 4096 RGBA entries
uniform sampler2D uStateA;
uniform sampler2D uStateB;

uniform vec3 uEye, uForward, uRight, uUp, uBoxLo, uBoxHi;
uniform float uTanHalf, uPerT;
uniform vec2 uSize;
uniform int uLevelCount, uGreedy, uAxes, uPairs; // 3 and 4: uniforms, so that these loops stay loops
uniform float uIso, uErt, uFlatGradient, uValueLo, uValueScale;
uniform ivec3 uInner, uSlotDims, uSlotGrid;
uniform int uGhost, uPageWidth, uMaxSteps;

layout(location = 0) out vec4 oStateA;
layout(location = 1) out vec4 oStateB;
layout(location = 2) out vec4 oColor;
layout(location = 3) out uvec4 oFeedback;

#define DVR 0
#define MIP 1
#define ISO 2
const float ENTRIES_1 = 4095.0;

struct Level { vec3 origin; float step; vec3 spacing; float ratio; vec3 inv; float endT; ivec3 dims; int base; ivec3 grid; };

Level level(int k) {
  Level L;
  vec4 a = texelFetch(uLevelF, ivec2(0, k), 0), b = texelFetch(uLevelF, ivec2(1, k), 0), c = texelFetch(uLevelF, ivec2(2, k), 0);
  ivec4 d = texelFetch(uLevelI, ivec2(0, k), 0), e = texelFetch(uLevelI, ivec2(1, k), 0);
  L.origin = a.xyz; L.step = a.w; L.spacing = b.xyz; L.ratio = b.w; L.inv = c.xyz; L.endT = c.w;
  L.dims = d.xyz; L.base = d.w; L.grid = e.xyz;
  return L;
}

float nanValue() { return uintBitsToFloat(0x7fc00000u); }
float negInf() { return uintBitsToFloat(0xff800000u); }

// Entry and exit of the ray through the level-0 box; false if it misses (raycaster.cpp clip()).
bool clipBox(vec3 eye, vec3 dir, out float t0, out float t1) {
  float near = 0.0, far = uintBitsToFloat(0x7f800000u);
  for (int a = 0; a < 3; ++a) {
    if (dir[a] == 0.0) {
      if (eye[a] < uBoxLo[a] || eye[a] > uBoxHi[a]) return false;
      continue;
    }
    float ta = (uBoxLo[a] - eye[a]) / dir[a], tb = (uBoxHi[a] - eye[a]) / dir[a];
    if (ta > tb) { float s = ta; ta = tb; tb = s; }
    near = max(near, ta);
    far = min(far, tb);
  }
  t0 = near; t1 = far;
  return near < far;
}

float boxExit(vec3 eye, vec3 dir, vec3 lo, vec3 hi) {
  float t = uintBitsToFloat(0x7f800000u);
  for (int a = 0; a < 3; ++a) {
    if (dir[a] > 0.0) t = min(t, (hi[a] - eye[a]) / dir[a]);
    else if (dir[a] < 0.0) t = min(t, (lo[a] - eye[a]) / dir[a]);
  }
  return t;
}

// brick_containing() and brick_world_box() of ray_guidance.hpp.
ivec3 brickContaining(Level L, vec3 p) {
  vec3 v = (p - L.origin) / L.spacing + 0.5;
  ivec3 pos;
  for (int a = 0; a < 3; ++a) {
    float b = v[a] > 0.0 ? v[a] / float(uInner[a]) : 0.0;
    float mx = float(L.grid[a] - 1);
    pos[a] = int(b < mx ? b : mx);
  }
  return pos;
}
void brickBox(Level L, ivec3 pos, out vec3 lo, out vec3 hi) {
  ivec3 b = pos * uInner;
  ivec3 e = min(b + uInner, L.dims);
  lo = L.origin + (vec3(b) - 0.5) * L.spacing;
  hi = L.origin + (vec3(e) - 0.5) * L.spacing;
}
int brickId(Level L, ivec3 pos) { return L.base + pos.x + L.grid.x * (pos.y + L.grid.y * pos.z); }
uvec4 pageEntry(int id) { return texelFetch(uPageTable, ivec2(id % uPageWidth, id / uPageWidth), 0); }

// A resident block: atlas origin of its slot, level voxel origin o (inner origin − ghost), extent n.
struct Block { ivec3 at; ivec3 o; ivec3 n; };
Block blockOf(Level L, ivec3 pos, uint slot1) {
  int s = int(slot1) - 1;
  Block B;
  B.at = ivec3(s % uSlotGrid.x, (s / uSlotGrid.x) % uSlotGrid.y, s / (uSlotGrid.x * uSlotGrid.y)) * uSlotDims;
  B.o = pos * uInner - uGhost;
  B.n = min(uInner, L.dims - pos * uInner) + 2 * uGhost;
  return B;
}

float voxel(ivec3 t) { return (float(texelFetch(uAtlas, t, 0).r) - uValueLo) * uValueScale; }

// Index and weight along one axis (ray_sampling.hpp trilinear()): clamped to the
// block, the weight from v itself so that a brick and the whole level agree.
void axis(float v, int o, int n, out int i0, out int i1, out float w) {
  float c = v - float(o);
  if (!(c > 0.0)) { i0 = 0; i1 = 0; w = 0.0; return; }
  if (c >= float(n - 1)) { i0 = n - 1; i1 = n - 1; w = 0.0; return; }
  float f = floor(v);
  i0 = int(f) - o;
  i1 = min(i0 + 1, n - 1);
  w = v - f;
}
// lerp(a, b, w) is a when w = 0 or a = b: ±Inf beside a finite voxel stays itself.
float lerpExact(float a, float b, float w) { return (w == 0.0 || a == b) ? a : a + (b - a) * w; }

// Loops with uniform bounds (uAxes = 3, uPairs = 4) keep the code SwiftShader
// compiles small; the arithmetic is ray_sampling.hpp's, in its order.
float trilinear(Block B, vec3 v) {
  ivec3 i0, i1;
  vec3 w;
  for (int a = 0; a < uAxes; ++a) {
    int lo, hi;
    float wa;
    axis(v[a], B.o[a], B.n[a], lo, hi, wa);
    i0[a] = lo;
    i1[a] = hi;
    w[a] = wa;
  }
  float c[4]; // c00, c10, c01, c11: lerps along x at (y0, z0), (y1, z0), (y0, z1), (y1, z1)
  for (int j = 0; j < uPairs; ++j) {
    int y = (j & 1) == 0 ? i0.y : i1.y;
    int z = (j & 2) == 0 ? i0.z : i1.z;
    c[j] = lerpExact(voxel(B.at + ivec3(i0.x, y, z)), voxel(B.at + ivec3(i1.x, y, z)), w.x);
  }
  return lerpExact(lerpExact(c[0], c[1], w.y), lerpExact(c[2], c[3], w.y), w.z);
}

// RGBA at table position u (linear between entries; NaN transparent; ends clamp).
vec4 lookupTF(float u) {
  if (isnan(u)) return vec4(0.0);
  float f = u > 0.0 ? (u < ENTRIES_1 ? u : ENTRIES_1) : 0.0;
  int i = int(f);
  int j = min(i + 1, 4095);
  float w = f - float(i);
  vec4 a = texelFetch(uTF, ivec2(i, 0), 0), b = texelFetch(uTF, ivec2(j, 0), 0);
  return a + (b - a) * w;
}

// Phong with a headlight, two-sided: central differences one voxel either side.
vec3 shade(Block B, Level L, vec3 v, vec3 dir, vec3 rgb) {
  vec3 g;
  for (int a = 0; a < uAxes; ++a) {
    vec3 lo = v, hi = v;
    lo[a] -= 1.0;
    hi[a] += 1.0;
    g[a] = (trilinear(B, hi) - trilinear(B, lo)) * 0.5 * L.inv[a];
  }
  float len = sqrt(dot(g, g));
  if (!(len > uFlatGradient)) return rgb; // flat: unshaded
  float ndotl = abs(dot(g, dir) / len);
  float p2 = ndotl * ndotl, p4 = p2 * p2, p8 = p4 * p4, p16 = p8 * p8, p32 = p16 * p16;
  return min(vec3(1.0), rgb * (0.3 + 0.7 * ndotl) + 0.25 * p32);
}

vec3 resolveColor(vec4 A) {
#if MODE == MIP
  return A.x == negInf() ? vec3(0.0) : lookupTF(A.x).rgb;
#elif MODE == ISO
  return A.w == 1.0 ? A.rgb : vec3(0.0);
#else
  return A.rgb;
#endif
}

void main() {
  ivec2 pix = ivec2(gl_FragCoord.xy);
  vec4 A = texelFetch(uStateA, pix, 0);
  vec4 B = texelFetch(uStateB, pix, 0);
  // Pixel (x, y) from the top left casts its ray through (x + 1/2, y + 1/2).
  float px = gl_FragCoord.x, py = uSize.y - gl_FragCoord.y;
  float sx = (2.0 * px / uSize.x - 1.0) * uTanHalf * uSize.x / uSize.y;
  float sy = (1.0 - 2.0 * py / uSize.y) * uTanHalf;
  vec3 dir = normalize(uForward + uRight * sx + uUp * sy);
  float t0, t1;
  bool inside = clipBox(uEye, dir, t0, t1);
  oFeedback = uvec4(0u);
  if (B.w == 0.0) { // a new view: start where the ray enters the box
#if MODE == MIP
    A = vec4(negInf(), 0.0, 0.0, 0.0);
#elif MODE == ISO
    A = vec4(nanValue(), 0.0, 0.0, 0.0);
#else
    A = vec4(0.0);
#endif
    if (!inside) {
      oStateA = A; oStateB = vec4(0.0, 0.0, 0.0, 3.0); oColor = vec4(0.0, 0.0, 0.0, 1.0);
      return;
    }
    B = vec4(t0 + 0.5 * level(0).step, 0.0, 0.0, 1.0);
  }
  if (B.w >= 2.0) { // finished or outside: nothing to march
    oStateA = A; oStateB = B; oColor = vec4(resolveColor(A), 1.0);
    return;
  }
  float tBase = B.x, i = B.y;
  int lev = int(B.z);
  Level L = level(lev);
  bool done = false, missed = false, unfinished = true;
  vec4 rA = A, rB = B;
  uint firstMiss = 0u, otherMiss = 0u, firstUsed = 0u, lastUsed = 0u;
  for (int it = 0; it < uMaxSteps; ++it) {
    float step = L.step;
    float t = tBase + i * step;
    if (t >= t1) { unfinished = false; break; }
    // The coarsest acceptable level for this footprint; only ever coarser along a ray.
    float foot = t * uPerT;
    int k = 0;
    while (k + 1 < uLevelCount && texelFetch(uThresholds, ivec2(k + 1, 0), 0).r <= foot) ++k;
    if (k != lev) {
      lev = k; L = level(k); tBase = t; i = 0.0; step = L.step;
    }
    vec3 p = uEye + dir * t;
    ivec3 pos = brickContaining(L, p);
    int id = brickId(L, pos);
    vec3 blo, bhi;
    brickBox(L, pos, blo, bhi);
    float tBrick = boxExit(uEye, dir, blo, bhi);
    uvec4 e = pageEntry(id);
#if MODE == MIP
    bool empty = !(uintBitsToFloat(e.z) > A.x);
#else
    bool empty = (e.w & 1u) != 0u;
#endif
    if (empty) {
      float n = ceil((tBrick - t) / step);
      float skip = n >= 1.0 ? n : 1.0;
#if MODE == ISO
      // Every sample in it lies on one side: its minimum stands in for the last.
      A.x = uintBitsToFloat(e.y);
      A.y = t + (skip - 1.0) * step;
#endif
      i += skip;
      continue;
    }
    uint slot = e.x;
    Level U = L;
    ivec3 usePos = pos;
    int useId = id;
    float tEnd = min(min(tBrick, t1), L.endT);
    if (slot == 0u) {
      if (!missed) {
        missed = true;
        rA = A; rB = vec4(tBase, i, float(lev), 1.0);
        firstMiss = uint(id) + 1u;
      } else {
        otherMiss = uint(id) + 1u;
      }
      // Algorithm 1, line 6: the finest coarser resident level (the coarsest is pinned).
      for (int kk = k + 1; kk < uLevelCount; ++kk) {
        Level C = level(kk);
        ivec3 cp = brickContaining(C, p);
        int cid = brickId(C, cp);
        uvec4 ce = pageEntry(cid);
        if (ce.x != 0u) {
          slot = ce.x; U = C; usePos = cp; useId = cid;
          vec3 clo, chi;
          brickBox(C, cp, clo, chi);
          tEnd = min(tEnd, boxExit(uEye, dir, clo, chi));
          break;
        }
        if (uGreedy != 0 && otherMiss == 0u) otherMiss = uint(cid) + 1u;
      }
      if (slot == 0u) { // nothing resident here at all: skip the brick unseen
        float n = ceil((tBrick - t) / step);
        i += n >= 1.0 ? n : 1.0;
        continue;
      }
    }
    if (firstUsed == 0u) firstUsed = uint(useId) + 1u;
    lastUsed = uint(useId) + 1u;
    Block blk = blockOf(U, usePos, slot);
    // Sample at least once: the point lies in (or on the face of) this brick.
    do {
      vec3 q = uEye + dir * t;
      vec3 v = (q - U.origin) * U.inv;
      float value = trilinear(blk, v);
#if MODE == MIP
      if (value > A.x) A.x = value; // NaN never wins
#elif MODE == ISO
      {
        bool crossed = !isnan(A.x) && !isnan(value) && ((A.x < uIso) != (value < uIso));
        if (!crossed) {
          A.x = value; A.y = t;
        } else {
          float w = (uIso - A.x) / (value - A.x);
          float th = A.y + (t - A.y) * w;
          vec3 vh = (uEye + dir * th - U.origin) * U.inv;
          A = vec4(shade(blk, U, vh, dir, lookupTF(uIso).rgb), 1.0);
          done = true;
        }
      }
#else
      vec4 c = lookupTF(value);
      float a = c.a;
      if (a > 0.0) {
        if (U.ratio != 1.0) a = 1.0 - pow(1.0 - a, U.ratio);
#if SHADING
        vec3 rgb = shade(blk, U, v, dir, c.rgb);
#else
        vec3 rgb = c.rgb;
#endif
        float wgt = (1.0 - A.a) * a;
        A.rgb += wgt * rgb;
        A.a += wgt;
        if (A.a >= uErt) done = true;
      }
#endif
      if (done) break;
      i += 1.0;
      t = tBase + i * step;
    } while (t < tEnd);
    if (done) { unfinished = false; break; }
  }
  oColor = vec4(resolveColor(A), 1.0);
  if (missed) {
    oStateA = rA; oStateB = rB;
  } else if (unfinished) { // the step bound ran out: go on next frame from here
    oStateA = A; oStateB = vec4(tBase, i, float(lev), 1.0);
    firstMiss = 0xffffffffu;
  } else {
    oStateA = A; oStateB = vec4(tBase, i, float(lev), 2.0);
  }
  oFeedback = uvec4(firstMiss, otherMiss, firstUsed, lastUsed);
}
`;

export const FULLSCREEN_VERTEX = `#version 300 es
// One triangle covering the viewport.
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
`;
