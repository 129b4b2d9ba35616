// The two small passes beside the ray march: the feedback reduction and the display.

// Feedback reduction: WebGL2 has no image load/store, so the dissertation's GPU hash
// table (§3.3.2, §3.5.3) becomes a render target per ray plus this pass, which
// folds each TILE×TILE block of rays into at most four distinct first-missing
// bricks, four other missing bricks and four sampled bricks. Neighbouring rays ask
// for the same bricks, so the readback shrinks by TILE² while losing little; what
// it drops is reported again by the next frame (a dropped report is not an error,
// §3.5.3: every frame still pages some ray's first missing brick).
export const TILE = 4;

export const REDUCE_FRAGMENT = `#version 300 es
precision highp float;
precision highp int;
precision highp usampler2D;
uniform usampler2D uFeedback;
uniform ivec2 uSize;
layout(location = 0) out uvec4 oFirst;
layout(location = 1) out uvec4 oOther;
layout(location = 2) out uvec4 oUsed;

void put(inout uvec4 set, inout int n, uint key) {
  if (key == 0u || n >= 4) return;
  for (int j = 0; j < 4; ++j) if (j < n && set[j] == key) return;
  set[n] = key;
  ++n;
}

void main() {
  ivec2 base = ivec2(gl_FragCoord.xy) * ${TILE};
  uvec4 first = uvec4(0u), other = uvec4(0u), used = uvec4(0u);
  int nf = 0, no = 0, nu = 0;
  for (int y = 0; y < ${TILE}; ++y) {
    for (int x = 0; x < ${TILE}; ++x) {
      ivec2 p = base + ivec2(x, y);
      if (p.x >= uSize.x || p.y >= uSize.y) continue;
      uvec4 f = texelFetch(uFeedback, p, 0);
      put(first, nf, f.x);
      put(other, no, f.y);
      put(used, nu, f.z);
      put(used, nu, f.w);
    }
  }
  oFirst = first;
  oOther = other;
  oUsed = used;
}
`;

// Shows the colour target on the canvas (clamped to 0..1 by the 8-bit canvas).
export const DISPLAY_FRAGMENT = `#version 300 es
precision highp float;
precision highp sampler2D;
uniform sampler2D uColor;
out vec4 oColor;
void main() {
  oColor = vec4(texelFetch(uColor, ivec2(gl_FragCoord.xy), 0).rgb, 1.0);
}
`;
