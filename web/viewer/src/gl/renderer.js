// The WebGL2 side of the viewer: the brick atlas (one 3-D texture of fixed size,
// slots of (inner + 2 × ghost) voxels per axis), the page table of every level
// (one integer texture, each level's bricks at its own base offset — one sampler
// for all levels, where a texture per level would need one texture unit each),
// per-level geometry, the transfer-function table, ray state in ping-pong float
// targets, and the passes: march (4 targets), feedback reduction, display.
import { MARCH_FRAGMENT, FULLSCREEN_VERTEX } from './march_shader.js';
import { DISPLAY_FRAGMENT, REDUCE_FRAGMENT, TILE } from './small_shaders.js';

const PAGE_WIDTH = 2048;

function compile(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
    const log = gl.getShaderInfoLog(s);
    gl.deleteShader(s);
    throw new Error(`shader compilation failed: ${log}`);
  }
  return s;
}

function program(gl, fragment) {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, FULLSCREEN_VERTEX));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, fragment));
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`shader link failed: ${gl.getProgramInfoLog(p)}`);
  const uniforms = {};
  const n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
  for (let i = 0; i < n; i++) {
    const info = gl.getActiveUniform(p, i);
    uniforms[info.name.replace(/\[0\]$/, '')] = gl.getUniformLocation(p, info.name);
  }
  return { p, uniforms };
}

function texture2D(gl, internal, w, h) {
  const t = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, t);
  gl.texStorage2D(gl.TEXTURE_2D, 1, internal, w, h);
  for (const [k, v] of [[gl.TEXTURE_MIN_FILTER, gl.NEAREST], [gl.TEXTURE_MAG_FILTER, gl.NEAREST],
    [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]]) gl.texParameteri(gl.TEXTURE_2D, k, v);
  return t;
}

// The slot grid of an atlas of at most `slots` slots within the 3-D texture size limit.
export function atlasGrid(slots, slotDims, maxSize) {
  const m = slotDims.map((s) => Math.max(0, Math.floor(maxSize / s)));
  const gx = Math.max(1, Math.min(m[0], Math.floor(Math.cbrt(slots))));
  const gy = Math.max(1, Math.min(m[1], Math.floor(Math.sqrt(slots / gx))));
  const gz = Math.max(0, Math.min(m[2], Math.floor(slots / (gx * gy))));
  return [gx, gy, gz];
}

export class GLRenderer {
  // `vol`: describeVolume(); `format`: TEXTURE_FORMATS entry; `slots`: the pool's size.
  constructor(canvas, { vol, format, slots, totalBricks, levelBase }) {
    const gl = canvas.getContext('webgl2', { antialias: false, alpha: false, depth: false, preserveDrawingBuffer: true });
    if (!gl) throw new Error('this browser has no WebGL2');
    if (!gl.getExtension('EXT_color_buffer_float')) throw new Error('WebGL2 without EXT_color_buffer_float (float render targets)');
    if (gl.getParameter(gl.MAX_DRAW_BUFFERS) < 4) throw new Error('WebGL2 with fewer than 4 draw buffers');
    this.gl = gl;
    this.canvas = canvas;
    this.vol = vol;
    this.format = format;
    this.levelBase = levelBase;
    this.slotDims = vol.inner.map((n) => n + 2 * vol.ghost);
    const max3d = gl.getParameter(gl.MAX_3D_TEXTURE_SIZE);
    this.slotGrid = atlasGrid(slots, this.slotDims, max3d);
    this.slots = this.slotGrid[0] * this.slotGrid[1] * this.slotGrid[2];
    if (this.slots === 0) {
      throw new Error(`a brick slot of ${this.slotDims.join('x')} voxels does not fit a ${max3d}³ 3-D texture`);
    }
    this.vao = gl.createVertexArray();
    this.marchPrograms = new Map(); // by mode and shading, compiled when first needed
    this.reduce = program(gl, REDUCE_FRAGMENT);
    this.display = program(gl, DISPLAY_FRAGMENT);
    this._makeAtlas();
    this._makeTables(totalBricks);
    this.size = [0, 0];
  }

  get atlasBytes() {
    return this.slots * this.slotDims[0] * this.slotDims[1] * this.slotDims[2] * this.format.bytes;
  }

  _makeAtlas() {
    const gl = this.gl;
    this.atlas = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_3D, this.atlas);
    const d = this.slotDims.map((s, a) => s * this.slotGrid[a]);
    gl.texStorage3D(gl.TEXTURE_3D, 1, gl[this.format.internal], d[0], d[1], d[2]);
    gl.texParameteri(gl.TEXTURE_3D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_3D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  }

  _makeTables(totalBricks) {
    const gl = this.gl;
    const vol = this.vol;
    const L = vol.levels.length;
    this.pageRows = Math.max(1, Math.ceil(totalBricks / PAGE_WIDTH));
    this.pageTable = texture2D(gl, gl.RGBA32UI, PAGE_WIDTH, this.pageRows);
    this.pageData = new Uint32Array(PAGE_WIDTH * this.pageRows * 4);
    this.levelF = texture2D(gl, gl.RGBA32F, 3, L);
    this.levelI = texture2D(gl, gl.RGBA32I, 2, L);
    this.thresholds = texture2D(gl, gl.R32F, L, 1);
    this.tf = texture2D(gl, gl.RGBA32F, 4096, 1);
    const lo = vol.boxLo;
    const ints = new Int32Array(L * 8);
    vol.levels.forEach((lv, k) => {
      for (let a = 0; a < 3; a++) {
        ints[k * 8 + a] = lv.dims[a];
        ints[k * 8 + 4 + a] = lv.grid[a];
      }
      ints[k * 8 + 3] = this.levelBase[k];
    });
    gl.bindTexture(gl.TEXTURE_2D, this.levelI);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, 2, L, gl.RGBA_INTEGER, gl.INT, ints);
    gl.bindTexture(gl.TEXTURE_2D, this.thresholds);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, L, 1, gl.RED, gl.FLOAT, Float32Array.from(vol.thresholds));
    // World coordinates relative to the box's low corner (in double here), so float32 keeps precision.
    this.levelFloats = vol.levels.map((lv) => [
      ...lv.origin.map((o, a) => o - lo[a]), lv.step,
      ...lv.spacing, lv.ratio,
      ...lv.spacing.map((s) => 1 / s), 0,
    ]);
  }

  // Per view: the distance at which each level stops being acceptable (threshold(k + 1) / perT).
  setLevelEnds(ends) {
    const gl = this.gl;
    const L = this.vol.levels.length;
    const f = new Float32Array(L * 12);
    this.levelFloats.forEach((v, k) => {
      f.set(v, k * 12);
      f[k * 12 + 11] = ends[k];
    });
    gl.bindTexture(gl.TEXTURE_2D, this.levelF);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, 3, L, gl.RGBA, gl.FLOAT, f);
  }

  setTransferTable(table) {
    const gl = this.gl;
    gl.bindTexture(gl.TEXTURE_2D, this.tf);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, 4096, 1, gl.RGBA, gl.FLOAT, table);
  }

  // Page-table entries: `entries` is [brickId, slot + 1 | 0, uMinBits, uMaxBits, flags] rows;
  // a full upload when `all` (after a transfer-function or mode change).
  writePageEntries(entries, all = false) {
    const gl = this.gl;
    gl.bindTexture(gl.TEXTURE_2D, this.pageTable);
    for (const [id, slot, mn, mx, flags] of entries) this.pageData.set([slot, mn, mx, flags], id * 4);
    if (all || entries.length > 64) {
      gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, PAGE_WIDTH, this.pageRows, gl.RGBA_INTEGER, gl.UNSIGNED_INT, this.pageData);
      return;
    }
    for (const [id] of entries) {
      gl.texSubImage2D(gl.TEXTURE_2D, 0, id % PAGE_WIDTH, Math.floor(id / PAGE_WIDTH), 1, 1, gl.RGBA_INTEGER,
        gl.UNSIGNED_INT, this.pageData, id * 4);
    }
  }

  // One brick's voxels (with ghosts, `dims` stored extent) into atlas slot `slot`.
  uploadBrick(slot, dims, data) {
    const gl = this.gl;
    const g = this.slotGrid;
    const at = [slot % g[0], Math.floor(slot / g[0]) % g[1], Math.floor(slot / (g[0] * g[1]))].map((s, a) => s * this.slotDims[a]);
    gl.bindTexture(gl.TEXTURE_3D, this.atlas);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.texSubImage3D(gl.TEXTURE_3D, 0, at[0], at[1], at[2], dims[0], dims[1], dims[2], gl[this.format.format],
      gl[this.format.type], data);
  }

  // (Re)allocates the ray state for a width × height view.
  resize(width, height) {
    if (this.size[0] === width && this.size[1] === height) return;
    const gl = this.gl;
    for (const t of this.targets ?? []) gl.deleteTexture(t);
    this.canvas.width = width;
    this.canvas.height = height;
    this.size = [width, height];
    const mk = (internal, w = width, h = height) => texture2D(gl, internal, w, h);
    this.state = [0, 1].map(() => ({ a: mk(gl.RGBA32F), b: mk(gl.RGBA32F) }));
    this.color = mk(gl.RGBA32F);
    this.feedback = mk(gl.RGBA32UI);
    this.tiles = [Math.ceil(width / TILE), Math.ceil(height / TILE)];
    this.reduced = [0, 1, 2].map(() => mk(gl.RGBA32UI, this.tiles[0], this.tiles[1]));
    this.targets = [this.state[0].a, this.state[0].b, this.state[1].a, this.state[1].b, this.color, this.feedback, ...this.reduced];
    this.fbos = [0, 1].map((s) => this._fbo([this.state[s].a, this.state[s].b, this.color, this.feedback]));
    this.reduceFbo = this._fbo(this.reduced);
    this.current = 0;
  }

  _fbo(textures) {
    const gl = this.gl;
    const f = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, f);
    textures.forEach((t, i) => gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + i, gl.TEXTURE_2D, t, 0));
    gl.drawBuffers(textures.map((_, i) => gl.COLOR_ATTACHMENT0 + i));
    const status = gl.checkFramebufferStatus(gl.FRAMEBUFFER);
    if (status !== gl.FRAMEBUFFER_COMPLETE) throw new Error(`framebuffer incomplete (0x${status.toString(16)})`);
    return f;
  }

  // A new view: every ray starts again where it enters the volume (state B status 0).
  resetRays() {
    const gl = this.gl;
    for (const f of this.fbos) {
      gl.bindFramebuffer(gl.FRAMEBUFFER, f);
      gl.clearBufferfv(gl.COLOR, 0, [0, 0, 0, 0]);
      gl.clearBufferfv(gl.COLOR, 1, [0, 0, 0, 0]);
    }
  }

  // One frame of the ray march; then the feedback, reduced and read back.
  async marchFrame(u) {
    const gl = this.gl;
    const [w, h] = this.size;
    const src = this.state[this.current];
    const dst = 1 - this.current;
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fbos[dst]);
    gl.viewport(0, 0, w, h);
    const key = `${u.mode}/${u.shading ? 1 : 0}`;
    if (!this.marchPrograms.has(key)) this.marchPrograms.set(key, program(gl, MARCH_FRAGMENT(this.format.sampler, u.mode, u.shading)));
    const { p, uniforms: m } = this.marchPrograms.get(key);
    gl.useProgram(p);
    gl.bindVertexArray(this.vao);
    const units = [
      ['uAtlas', gl.TEXTURE_3D, this.atlas], ['uPageTable', gl.TEXTURE_2D, this.pageTable],
      ['uLevelF', gl.TEXTURE_2D, this.levelF], ['uLevelI', gl.TEXTURE_2D, this.levelI],
      ['uThresholds', gl.TEXTURE_2D, this.thresholds], ['uTF', gl.TEXTURE_2D, this.tf],
      ['uStateA', gl.TEXTURE_2D, src.a], ['uStateB', gl.TEXTURE_2D, src.b],
    ];
    units.forEach(([name, target, tex], i) => {
      gl.activeTexture(gl.TEXTURE0 + i);
      gl.bindTexture(target, tex);
      gl.uniform1i(m[name], i);
    });
    const lo = this.vol.boxLo;
    const rel = (v) => v.map((x, a) => x - lo[a]);
    gl.uniform3fv(m.uEye, rel(u.camera.eye));
    gl.uniform3fv(m.uForward, u.camera.forward);
    gl.uniform3fv(m.uRight, u.camera.right);
    gl.uniform3fv(m.uUp, u.camera.up);
    gl.uniform3fv(m.uBoxLo, [0, 0, 0]);
    gl.uniform3fv(m.uBoxHi, rel(this.vol.boxHi));
    gl.uniform1f(m.uTanHalf, u.camera.tanHalf);
    gl.uniform1f(m.uPerT, u.perT);
    gl.uniform2f(m.uSize, w, h);
    gl.uniform1i(m.uLevelCount, this.vol.levels.length);
    gl.uniform1i(m.uGreedy, u.greedy ? 1 : 0);
    gl.uniform1i(m.uAxes, 3);
    gl.uniform1i(m.uPairs, 4);
    const optional = [['uIso', u.iso], ['uErt', u.ert], ['uFlatGradient', u.flatGradient]];
    for (const [name, value] of optional) if (m[name]) gl.uniform1f(m[name], value); // not in every variant
    gl.uniform1f(m.uValueLo, u.valueLo);
    gl.uniform1f(m.uValueScale, u.valueScale);
    gl.uniform3iv(m.uInner, this.vol.inner);
    gl.uniform3iv(m.uSlotDims, this.slotDims);
    gl.uniform3iv(m.uSlotGrid, this.slotGrid);
    gl.uniform1i(m.uGhost, this.vol.ghost);
    gl.uniform1i(m.uPageWidth, PAGE_WIDTH);
    gl.uniform1i(m.uMaxSteps, u.maxSteps);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    this.current = dst;
    return this._reduceAndRead();
  }

  _reduceAndRead() {
    const gl = this.gl;
    const [tw, th] = this.tiles;
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.reduceFbo);
    gl.viewport(0, 0, tw, th);
    const { p, uniforms: r } = this.reduce;
    gl.useProgram(p);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.feedback);
    gl.uniform1i(r.uFeedback, 0);
    gl.uniform2i(r.uSize, this.size[0], this.size[1]);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    return this._readAsync([0, 1, 2].map((i) => ({ attachment: i, w: tw, h: th, format: gl.RGBA_INTEGER, type: gl.UNSIGNED_INT,
      Array: Uint32Array }))).then(([first, other, used]) => ({ first, other, used }));
  }

  // readPixels into pixel-pack buffers, then a fence: the page never stalls on the GPU
  // (a synchronous readPixels does, and WebGL warns about it).
  async _readAsync(reads) {
    const gl = this.gl;
    const buffers = reads.map((r) => {
      const b = gl.createBuffer();
      const bytes = r.w * r.h * 4 * r.Array.BYTES_PER_ELEMENT;
      gl.bindBuffer(gl.PIXEL_PACK_BUFFER, b);
      gl.bufferData(gl.PIXEL_PACK_BUFFER, bytes, gl.STREAM_READ);
      gl.readBuffer(gl.COLOR_ATTACHMENT0 + r.attachment);
      gl.readPixels(0, 0, r.w, r.h, r.format, r.type, 0);
      return b;
    });
    gl.bindBuffer(gl.PIXEL_PACK_BUFFER, null);
    const fence = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
    gl.flush();
    for (;;) {
      const s = gl.clientWaitSync(fence, 0, 0);
      if (s === gl.ALREADY_SIGNALED || s === gl.CONDITION_SATISFIED) break;
      if (s === gl.WAIT_FAILED) throw new Error('waiting for the GPU failed');
      await new Promise((ok) => setTimeout(ok, 1));
    }
    gl.deleteSync(fence);
    const out = reads.map((r, i) => {
      const a = new r.Array(r.w * r.h * 4);
      gl.bindBuffer(gl.PIXEL_PACK_BUFFER, buffers[i]);
      gl.getBufferSubData(gl.PIXEL_PACK_BUFFER, 0, a);
      gl.deleteBuffer(buffers[i]);
      return a;
    });
    gl.bindBuffer(gl.PIXEL_PACK_BUFFER, null);
    return out;
  }

  // Draws the last frame's colours onto the canvas.
  present() {
    const gl = this.gl;
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, this.size[0], this.size[1]);
    const { p, uniforms: d } = this.display;
    gl.useProgram(p);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.color);
    gl.uniform1i(d.uColor, 0);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
  }

  // The last frame as 8-bit RGB rows from the top, each channel round(255 × clamp(v, 0, 1))
  // — what brick-view writes to its PNG (spec/RENDERING.md §5).
  async readImage() {
    const gl = this.gl;
    const [w, h] = this.size;
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fbos[this.current]);
    const [f] = await this._readAsync([{ attachment: 2, w, h, format: gl.RGBA, type: gl.FLOAT, Array: Float32Array }]);
    const rgb = new Uint8Array(w * h * 3);
    for (let y = 0; y < h; y++) {
      for (let x = 0; x < w; x++) {
        const s = ((h - 1 - y) * w + x) * 4;
        const d = (y * w + x) * 3;
        for (let c = 0; c < 3; c++) {
          const v = f[s + c];
          rgb[d + c] = v >= 1 ? 255 : v > 0 ? Math.round(Math.fround(v * 255)) : 0; // lround(v × 255.f)
        }
      }
    }
    return { width: w, height: h, rgb };
  }
}
