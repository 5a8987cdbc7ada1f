// The btf viewer: decodes each file on the GPU from its per-channel factors
// (B[pair, texel] = Σ_k P[pair, k]·T[texel, k]) and shades every pixel as btf-render does:
// the camera ray is traced against the analytic shape in the fragment shader, light and
// view are taken into the local frame, and the value is the barycentric interpolation over
// btf-render's own triangulation of the parabolic disk (sent by the server), at the nearest
// texel, times the irradiance and the exposure, then clamped and sRGB-encoded.
'use strict';
(() => {
  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.search);
  const canvas = $('view');
  const gl = canvas.getContext('webgl2', {
    preserveDrawingBuffer: true, antialias: false, premultipliedAlpha: false, alpha: false,
  });
  const state = {
    light: [45, -45], camera: [35, -90], distance: 4, fov: 40, exposure: 1,
    shape: 'sphere', tiling: 1, size: 512, layout: 'single', showB: false, diffScale: 4,
  };
  const SHAPES = { plane: 0, sphere: 1, cylinder: 2, cloth: 3 };
  const ROW = 1024; // texels per row of a triangulation texture
  const materials = [];
  let files = [];
  let program = null;
  let timing = { start: 0, firstFrameMs: null }; // from the navigation's start

  function status(text, error) {
    $('status').textContent = text;
    $('status').className = error ? 'error' : '';
  }
  function bar(fraction) {
    $('bar').firstElementChild.style.width = `${Math.round(100 * Math.min(1, fraction))}%`;
  }

  // ---- the shader ---------------------------------------------------------------------
  const VERTEX = `#version 300 es
  void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
  }`;

  const FRAGMENT = `#version 300 es
  precision highp float;
  precision highp int;
  precision highp sampler2D;
  precision highp sampler2DArray;
  struct Mat {
    ivec2 size; int nc; int quads;
    ivec4 lOff; ivec4 vOff; int lReal; int vReal; float lR; float vR; int lGrid; int vGrid;
    int model11;
  };
  uniform Mat uA; uniform Mat uB;
  uniform sampler2DArray uTexA, uPairA, uTexB, uPairB;
  uniform sampler2D uLA, uVA, uLB, uVB;
  uniform vec4 uViewport;
  uniform vec3 uEye, uForward, uRight, uUp, uLight;
  uniform float uTanHalf, uScale, uTiling, uDiff;
  uniform int uShape, uMode;
  uniform mat3 uYuvToRgb;
  uniform float uEpsilon;
  out vec4 outColor;

  const float PI = 3.141592653589793;
  const float EPS_T = 1e-6;
  const float CLOTH_A = 0.1, CLOTH_K = 2.5 * PI, CLOTH_B = 0.8, CLOTH_M = 1.5 * PI;

  struct Hit { float t; vec3 p; vec3 n; vec3 tg; vec3 bt; vec2 uv; };

  Hit makeHit(float t, vec3 p, vec3 n, vec3 hint, vec2 uv) {
    vec3 tg = hint - n * dot(hint, n);
    if (dot(tg, tg) < 1e-20) {
      vec3 other = abs(n.x) < 0.9 ? vec3(1, 0, 0) : vec3(0, 1, 0);
      tg = other - n * dot(other, n);
    }
    tg = normalize(tg);
    return Hit(t, p, n, tg, cross(n, tg), uv);
  }
  vec3 toLocal(Hit h, vec3 d) { return vec3(dot(d, h.tg), dot(d, h.bt), dot(d, h.n)); }

  bool slab(vec3 o, vec3 d, vec3 lo, vec3 hi, out float t0, out float t1) {
    t0 = 0.0; t1 = 1e30;
    for (int k = 0; k < 3; k++) {
      if (abs(d[k]) < 1e-30) {
        if (o[k] < lo[k] || o[k] > hi[k]) return false;
      } else {
        float a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
        t0 = max(t0, min(a, b)); t1 = min(t1, max(a, b));
      }
    }
    return t0 <= t1;
  }
  vec3 cloth(float x, float y) {
    float sm = sin(CLOTH_M * y), cm = cos(CLOTH_M * y);
    float ph = CLOTH_K * x + CLOTH_B * sm;
    float s = sin(ph), c = cos(ph);
    return vec3(CLOTH_A * s, CLOTH_A * CLOTH_K * c, CLOTH_A * c * CLOTH_B * CLOTH_M * cm);
  }
  float gCloth(vec3 o, vec3 d, float t) { vec3 p = o + d * t; return p.z - cloth(p.x, p.y).x; }
  float bisect(vec3 o, vec3 d, float a, float b, float side) {
    for (int i = 0; i < 40; i++) {
      float m = 0.5 * (a + b);
      if (sign(gCloth(o, d, m)) == side) a = m; else b = m;
    }
    return 0.5 * (a + b);
  }
  // The CPU's march: steps of |g|/L (never over a zero), at least 1e-3, bisecting a crossing.
  bool marchCloth(vec3 o, vec3 d, float t0, float t1, out float hit) {
    float lip = sqrt(1.0 + pow(CLOTH_A * CLOTH_K, 2.0) + pow(CLOTH_A * CLOTH_B * CLOTH_M, 2.0));
    float t = t0, gt = gCloth(o, d, t0), side = sign(gt);
    for (int i = 0; i < 10000; i++) {
      if (abs(gt) < 1e-7) { hit = t; return true; }
      float next = t + max(abs(gt) / lip, 1e-3);
      if (next > t1) {
        if (sign(gCloth(o, d, t1)) == side) return false;
        hit = bisect(o, d, t, t1, side); return true;
      }
      float gn = gCloth(o, d, next);
      if (sign(gn) != side) { hit = bisect(o, d, t, next, side); return true; }
      t = next; gt = gn;
    }
    return false;
  }

  bool intersect(vec3 o, vec3 d, out Hit h) {
    if (uShape == 0) {
      if (abs(d.z) < 1e-30) return false;
      float t = -o.z / d.z; vec3 p = o + d * t;
      if (!(t > EPS_T && abs(p.x) <= 1.0 && abs(p.y) <= 1.0)) return false;
      h = makeHit(t, p, vec3(0, 0, 1), vec3(1, 0, 0), vec2((p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0));
      return true;
    }
    if (uShape == 1) {
      float b = dot(o, d), c = dot(o, o) - 1.0, disc = b * b - c;
      if (disc < 0.0) return false;
      float s = sqrt(disc);
      float t = -b - s > EPS_T ? -b - s : -b + s;
      if (t <= EPS_T) return false;
      vec3 p = o + d * t; vec3 n = normalize(p);
      float theta = acos(clamp(n.z, -1.0, 1.0)), phi = atan(n.y, n.x);
      h = makeHit(t, p, n, vec3(-n.y, n.x, 0), vec2(phi / PI, 1.0 - theta / PI));
      return true;
    }
    if (uShape == 2) {
      float r = 0.5; bool found = false; h.t = 1e30;
      float a = d.x * d.x + d.y * d.y;
      if (a > 1e-30) {
        float b = o.x * d.x + o.y * d.y, c = o.x * o.x + o.y * o.y - r * r;
        float disc = b * b - a * c;
        if (disc >= 0.0) {
          for (int i = 0; i < 2; i++) {
            float t = (-b + (i == 0 ? -1.0 : 1.0) * sqrt(disc)) / a; vec3 p = o + d * t;
            if (t > EPS_T && abs(p.z) <= 1.0 && t < h.t) {
              vec3 n = normalize(vec3(p.x / r, p.y / r, 0));
              h = makeHit(t, p, n, vec3(-n.y, n.x, 0),
                          vec2(atan(p.y, p.x) / (2.0 * PI), (p.z + 1.0) / PI));
              found = true;
            }
          }
        }
      }
      if (abs(d.z) > 1e-30) {
        for (int i = 0; i < 2; i++) {
          float cap = i == 0 ? 1.0 : -1.0;
          float t = (cap - o.z) / d.z; vec3 p = o + d * t;
          if (t > EPS_T && p.x * p.x + p.y * p.y <= r * r && t < h.t) {
            h = makeHit(t, p, vec3(0, 0, cap), vec3(1, 0, 0), vec2(p.x / PI, cap * p.y / PI));
            found = true;
          }
        }
      }
      return found;
    }
    float t0, t1, t;
    if (!slab(o, d, vec3(-1, -1, -CLOTH_A), vec3(1, 1, CLOTH_A), t0, t1)) return false;
    if (!marchCloth(o, d, t0, t1, t) || t <= EPS_T) return false;
    vec3 p = o + d * t; vec3 g = cloth(p.x, p.y);
    h = makeHit(t, p, normalize(vec3(-g.y, -g.z, 1)), vec3(1, 0, g.y),
                vec2((p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0));
    return true;
  }
  bool occluded(Hit h, vec3 dir) {
    if (uShape != 3) return false;
    // A larger offset than the CPU's 1e-6: f32 positions carry ~1e-7 of rounding.
    vec3 o = h.p + h.n * 1e-4;
    float t0, t1, t;
    if (!slab(o, dir, vec3(-1, -1, -CLOTH_A), vec3(1, 1, CLOTH_A), t0, t1)) return false;
    return marchCloth(o, dir, t0, t1, t);
  }

  // ---- btf-render's barycentric interpolation on the parabolic disk --------------------
  vec4 row(sampler2D s, int base, int i) { return texelFetch(s, ivec2(i % ${ROW}, base + i / ${ROW}), 0); }
  float orient(vec2 a, vec2 b, vec2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }
  struct W { ivec3 i; vec3 w; };
  W weights(sampler2D s, ivec4 off, int real, float R, int grid, vec2 p) {
    float cell = 2.0 * R / float(grid);
    int gx = clamp(int(floor((p.x + R) / cell)), 0, grid - 1);
    int gy = clamp(int(floor((p.y + R) / cell)), 0, grid - 1);
    int t = int(row(s, off.w, gy * grid + gx).x);
    ivec3 tri; vec2 v[3];
    for (int s2 = 0; s2 < 1024; s2++) {
      tri = ivec3(row(s, off.x, t).xyz);
      v[0] = row(s, off.z, tri.x).xy; v[1] = row(s, off.z, tri.y).xy; v[2] = row(s, off.z, tri.z).xy;
      vec3 nb = row(s, off.y, t).xyz;
      int next = -1;
      for (int k = 0; k < 3; k++) {
        if (orient(v[(k + 1) % 3], v[(k + 2) % 3], p) < 0.0 && nb[k] >= 0.0) { next = int(nb[k]); break; }
      }
      if (next < 0) break;
      t = next;
    }
    float area = orient(v[0], v[1], v[2]);
    vec3 b = vec3(orient(v[1], v[2], p), orient(v[2], v[0], p), orient(v[0], v[1], p)) / area;
    if (any(lessThan(b, vec3(0)))) {
      b = max(b, vec3(0));
      float sb = b.x + b.y + b.z;
      b = sb > 0.0 ? b / sb : vec3(1.0 / 3.0);
    }
    W o; o.i = ivec3(0); o.w = vec3(0);
    float sum = 0.0; int n = 0;
    for (int k = 0; k < 3; k++) {
      if (tri[k] < real && b[k] > 0.0) { o.i[n] = tri[k]; o.w[n] = b[k]; sum += b[k]; n++; }
    }
    if (n == 0) {
      o.i[0] = tri.x < real ? tri.x : (tri.y < real ? tri.y : (tri.z < real ? tri.z : 0));
      o.w[0] = 1.0;
    } else {
      o.w /= sum;
    }
    return o;
  }
  int texel(float t, int n) { return min(int(fract(t * uTiling) * float(n)), n - 1); }

  vec3 decode11(vec3 d) {
    float ye = exp(d.x);
    return uYuvToRgb * vec3(ye - uEpsilon, d.y * ye, d.z * ye);
  }
  vec3 shade(Mat m, sampler2DArray tex, sampler2DArray pairs, sampler2D li, sampler2D vi,
             vec2 uv, vec2 pl, vec2 pv) {
    W wl = weights(li, m.lOff, m.lReal, m.lR, m.lGrid, pl);
    W wv = weights(vi, m.vOff, m.vReal, m.vR, m.vGrid, pv);
    ivec2 tx = ivec2(texel(uv.x, m.size.x), texel(uv.y, m.size.y));
    vec3 out3 = vec3(0);
    if (m.model11 == 1) {
      // Colour model 11 is not linear: each sample is decoded, then weighted (btf-io
      // decodes every stored value before btf-render interpolates).
      for (int j = 0; j < 3; j++) {
        if (wv.w[j] == 0.0) continue;
        for (int i = 0; i < 3; i++) {
          if (wl.w[i] == 0.0) continue;
          vec3 d = vec3(0);
          for (int c = 0; c < 3; c++) {
            for (int q = 0; q < m.quads; q++) {
              int layer = c * m.quads + q;
              d[c] += dot(texelFetch(pairs, ivec3(wl.i[i], wv.i[j], layer), 0),
                          texelFetch(tex, ivec3(tx, layer), 0));
            }
          }
          out3 += wl.w[i] * wv.w[j] * decode11(d);
        }
      }
      return out3;
    }
    for (int c = 0; c < m.nc; c++) {
      float acc = 0.0;
      for (int q = 0; q < m.quads; q++) {
        int layer = c * m.quads + q;
        vec4 p = vec4(0);
        for (int j = 0; j < 3; j++) {
          if (wv.w[j] == 0.0) continue;
          vec4 acc4 = vec4(0);
          for (int i = 0; i < 3; i++) {
            if (wl.w[i] == 0.0) continue;
            acc4 += wl.w[i] * texelFetch(pairs, ivec3(wl.i[i], wv.i[j], layer), 0);
          }
          p += wv.w[j] * acc4;
        }
        acc += dot(p, texelFetch(tex, ivec3(tx, layer), 0));
      }
      out3[c] = acc;
    }
    return m.nc == 1 ? vec3(out3.x) : out3;
  }
  float srgb(float x) {
    x = clamp(x, 0.0, 1.0);
    return x <= 0.0031308 ? 12.92 * x : min(1.055 * pow(x, 1.0 / 2.4) - 0.055, 1.0);
  }
  vec3 ramp(float x) {
    x = clamp(x, 0.0, 1.0);
    return clamp(vec3(3.0 * x, 3.0 * x - 1.0, 3.0 * x - 2.0), 0.0, 1.0);
  }
  vec4 encodeTexel(ivec2 t) {
    ivec2 v = t + 1;
    return vec4(float(v.x & 255), float(v.x >> 8), float(v.y & 255), float(v.y >> 8)) / 255.0;
  }

  void main() {
    vec2 f = gl_FragCoord.xy - uViewport.xy;
    float aspect = uViewport.z / uViewport.w;
    float sx = (2.0 * f.x / uViewport.z - 1.0) * uTanHalf * aspect;
    float sy = (2.0 * f.y / uViewport.w - 1.0) * uTanHalf;
    vec3 d = normalize(uForward + uRight * sx + uUp * sy);
    Hit h;
    outColor = vec4(0, 0, 0, uMode >= 3 ? 0.0 : 1.0);
    if (!intersect(uEye, d, h)) return;
    if (uMode == 3) { outColor = encodeTexel(ivec2(texel(h.uv.x, uA.size.x), texel(h.uv.y, uA.size.y))); return; }
    if (uMode == 4) { outColor = encodeTexel(ivec2(texel(h.uv.x, uB.size.x), texel(h.uv.y, uB.size.y))); return; }
    vec3 l = toLocal(h, uLight), v = toLocal(h, -d);
    if (l.z <= 0.0 || v.z <= 0.0 || occluded(h, uLight)) return;
    vec2 pl = l.xy / (1.0 + l.z), pv = v.xy / (1.0 + v.z);
    vec3 c;
    if (uMode == 0 || uMode == 5) c = shade(uA, uTexA, uPairA, uLA, uVA, h.uv, pl, pv);
    if (uMode == 1) c = shade(uB, uTexB, uPairB, uLB, uVB, h.uv, pl, pv);
    if (uMode == 2) {
      vec3 a = shade(uA, uTexA, uPairA, uLA, uVA, h.uv, pl, pv);
      vec3 b = shade(uB, uTexB, uPairB, uLB, uVB, h.uv, pl, pv);
      vec3 e = abs(a - b) * uScale;
      outColor = vec4(ramp((e.r + e.g + e.b) / 3.0 * uDiff), 1);
      return;
    }
    c *= uScale;
    // Mode 5: the linear values, for the automatic exposure (a float target).
    outColor = uMode == 5 ? vec4(max(c.r, max(c.g, c.b)), 0, 0, 1)
                          : vec4(srgb(c.r), srgb(c.g), srgb(c.b), 1);
  }`;

  function compile() {
    const make = (type, src) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, make(gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(p, make(gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    return p;
  }

  // ---- data ---------------------------------------------------------------------------
  function halfToFloat(h) {
    const s = h & 0x8000 ? -1 : 1, e = (h >> 10) & 31, m = h & 1023;
    if (e === 0) return s * m * 2 ** -24;
    if (e === 31) return m ? NaN : s * Infinity;
    return s * (1 + m / 1024) * 2 ** (e - 15);
  }

  function interpTexture(ip) {
    const sections = [ip.triangles.length / 3, ip.neighbours.length / 3, ip.points.length / 2,
      ip.start.length];
    const rows = sections.map((n) => Math.max(1, Math.ceil(n / ROW)));
    const off = [0, rows[0], rows[0] + rows[1], rows[0] + rows[1] + rows[2]];
    const height = off[3] + rows[3];
    const data = new Float32Array(ROW * height * 4);
    const put = (section, i, values) => data.set(values, ((off[section] * ROW) + i) * 4);
    for (let t = 0; t < sections[0]; t++) {
      put(0, t, ip.triangles.slice(3 * t, 3 * t + 3));
      put(1, t, ip.neighbours.slice(3 * t, 3 * t + 3));
    }
    for (let i = 0; i < sections[2]; i++) put(2, i, ip.points.slice(2 * i, 2 * i + 2));
    for (let i = 0; i < sections[3]; i++) put(3, i, [ip.start[i]]);
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, ROW, height, 0, gl.RGBA, gl.FLOAT, data);
    nearest(gl.TEXTURE_2D);
    return { tex, off, real: ip.real, radius: ip.radius, grid: ip.grid };
  }
  function nearest(target) {
    gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.texParameteri(target, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(target, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  }
  function arrayTexture(values, width, height, layers, half) {
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, tex);
    gl.texImage3D(gl.TEXTURE_2D_ARRAY, 0, half ? gl.RGBA16F : gl.RGBA32F, width, height, layers,
      0, gl.RGBA, half ? gl.HALF_FLOAT : gl.FLOAT, values);
    nearest(gl.TEXTURE_2D_ARRAY);
    return tex;
  }

  function query() {
    const q = new URLSearchParams();
    if ($('components').value) q.set('components', $('components').value);
    q.set('precision', $('precision').value);
    if ($('crop').value.trim()) q.set('crop', $('crop').value.trim());
    return q.toString();
  }

  async function fetchChecked(url) {
    const r = await fetch(url);
    if (!r.ok) {
      let msg = `${r.status}`;
      try { msg = (await r.json()).error; } catch (_) { /* not JSON */ }
      throw new Error(msg);
    }
    return r;
  }

  async function load(index) {
    const q = query();
    let polling = true;
    const poll = async () => {
      while (polling) {
        try {
          const p = await (await fetch('/api/progress')).json();
          if (polling && p.total) {
            status(`${files[index].name}: ${p.task} ${p.done}/${p.total}`);
            bar(p.done / p.total);
          }
        } catch (_) { /* the server is busy; try again */ }
        await new Promise((r) => setTimeout(r, 250));
      }
    };
    poll();
    let meta;
    try {
      meta = await (await fetchChecked(`/api/file/${index}/meta?${q}`)).json();
    } finally {
      polling = false;
    }
    const r = await fetchChecked(`/api/file/${index}/data?${q}`);
    const total = Number(r.headers.get('Content-Length')) || 0;
    const reader = r.body.getReader();
    const blob = new Uint8Array(total);
    let got = 0;
    for (;;) {
      const { done, value } = await reader.read();
      if (done) break;
      blob.set(value, got);
      got += value.length;
      status(`${files[index].name}: downloading ${(got / 1e6).toFixed(1)} of ${(total / 1e6).toFixed(1)} MB`);
      bar(got / total);
    }
    const half = meta.precision === 'f16';
    const raw = half ? new Uint16Array(blob.buffer) : new Float32Array(blob.buffer);
    const texVals = raw.subarray(0, meta.texel_values);
    const pairVals = raw.subarray(meta.texel_values, meta.texel_values + meta.pair_values);
    const layers = meta.channels * meta.quads;
    const m = {
      meta,
      half,
      texVals,
      pairVals,
      tex: arrayTexture(texVals, meta.width, meta.height, layers, half),
      pairs: arrayTexture(pairVals, meta.lights, meta.views, layers, half),
      li: interpTexture(meta.light_interp),
      vi: interpTexture(meta.view_interp),
    };
    materials[index] = m;
    return m;
  }

  // ---- drawing ------------------------------------------------------------------------
  function dirVec(theta, phi) {
    const t = theta * Math.PI / 180, f = phi * Math.PI / 180;
    return [Math.sin(t) * Math.cos(f), Math.sin(t) * Math.sin(f), Math.cos(t)];
  }
  // btf-render's camera frame (in f64 here, handed to the shader).
  function cameraFrame() {
    const dir = dirVec(state.camera[0], state.camera[1]);
    const eye = dir.map((x) => x * state.distance);
    const fwd = dir.map((x) => -x);
    let up = [0, 0, 1].map((z, k) => z - fwd[k] * fwd[2]);
    if (up[0] ** 2 + up[1] ** 2 + up[2] ** 2 < 1e-20) {
      const f = state.camera[1] * Math.PI / 180, s = Math.sign(Math.cos(state.camera[0] * Math.PI / 180));
      up = [-Math.cos(f) * s, -Math.sin(f) * s, 0];
    }
    const n = Math.hypot(...up);
    up = up.map((x) => x / n);
    const right = [fwd[1] * up[2] - fwd[2] * up[1], fwd[2] * up[0] - fwd[0] * up[2],
      fwd[0] * up[1] - fwd[1] * up[0]];
    return { eye, fwd, right, up };
  }

  function panels() {
    if (materials.length < 2 || state.layout === 'single') return [state.showB ? 1 : 0];
    return state.layout === 'side' ? [0, 1] : [0, 1, 2];
  }

  function setMaterial(name, m, unitBase) {
    const u = (n) => gl.getUniformLocation(program, n);
    const M = m.meta;
    gl.uniform2i(u(`${name}.size`), M.width, M.height);
    gl.uniform1i(u(`${name}.nc`), M.channels);
    gl.uniform1i(u(`${name}.quads`), M.quads);
    gl.uniform4iv(u(`${name}.lOff`), m.li.off);
    gl.uniform4iv(u(`${name}.vOff`), m.vi.off);
    gl.uniform1i(u(`${name}.lReal`), m.li.real);
    gl.uniform1i(u(`${name}.vReal`), m.vi.real);
    gl.uniform1f(u(`${name}.lR`), m.li.radius);
    gl.uniform1f(u(`${name}.vR`), m.vi.radius);
    gl.uniform1i(u(`${name}.lGrid`), m.li.grid);
    gl.uniform1i(u(`${name}.vGrid`), m.vi.grid);
    gl.uniform1i(u(`${name}.model11`), M.model11 ? 1 : 0);
    gl.uniformMatrix3fv(u('uYuvToRgb'), true, M.yuv_to_rgb.flat());
    gl.uniform1f(u('uEpsilon'), M.epsilon);
    const suffix = name.slice(1);
    const bind = (unit, target, tex, sampler) => {
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(target, tex);
      gl.uniform1i(u(sampler), unit);
    };
    bind(unitBase, gl.TEXTURE_2D_ARRAY, m.tex, `uTex${suffix}`);
    bind(unitBase + 1, gl.TEXTURE_2D_ARRAY, m.pairs, `uPair${suffix}`);
    bind(unitBase + 2, gl.TEXTURE_2D, m.li.tex, `uL${suffix}`);
    bind(unitBase + 3, gl.TEXTURE_2D, m.vi.tex, `uV${suffix}`);
  }

  // Draws every panel (or, with `mode`, one panel of that mode into the bound target).
  function drawPanels(list, mode) {
    const size = state.size;
    const u = (n) => gl.getUniformLocation(program, n);
    gl.useProgram(program);
    setMaterial('uA', materials[0], 0);
    setMaterial('uB', materials[1] || materials[0], 4);
    const f = cameraFrame();
    gl.uniform3fv(u('uEye'), f.eye);
    gl.uniform3fv(u('uForward'), f.fwd);
    gl.uniform3fv(u('uRight'), f.right);
    gl.uniform3fv(u('uUp'), f.up);
    gl.uniform3fv(u('uLight'), dirVec(state.light[0], state.light[1]));
    gl.uniform1f(u('uTanHalf'), Math.tan(state.fov * Math.PI / 360));
    gl.uniform1f(u('uScale'), mode === 5 ? 1 : state.exposure);
    gl.uniform1f(u('uTiling'), state.tiling);
    gl.uniform1f(u('uDiff'), state.diffScale);
    gl.uniform1i(u('uShape'), SHAPES[state.shape]);
    list.forEach((panel, k) => {
      gl.viewport(k * size, 0, size, size);
      gl.uniform4f(u('uViewport'), k * size, 0, size, size);
      gl.uniform1i(u('uMode'), mode === undefined ? panel : mode);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
    });
  }

  function layoutCanvas() {
    const list = panels();
    const w = state.size * list.length, h = state.size;
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    // One canvas pixel per device pixel: the picture is the renderer's, not a resampling.
    canvas.style.width = `${w / devicePixelRatio}px`;
    canvas.style.height = `${h / devicePixelRatio}px`;
    const names = ['A', 'B', `|A − B| × ${state.diffScale}`];
    $('panel-labels').innerHTML = '';
    for (const p of list) {
      const s = document.createElement('span');
      s.style.width = `${state.size / devicePixelRatio}px`;
      s.textContent = materials.length > 1 ? `${names[p]}${p < 2 ? `: ${files[p].name}` : ''}` : files[0].name;
      $('panel-labels').appendChild(s);
    }
    return list;
  }

  function draw() {
    if (!materials[0]) return;
    const list = layoutCanvas();
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    drawPanels(list);
    if (timing.firstFrameMs === null) {
      gl.finish();
      timing.firstFrameMs = performance.now() - timing.start;
    }
    drawWidgets();
    drawColorbar();
  }

  let pending = null;
  function redraw() {
    if (pending === null) pending = requestAnimationFrame(() => { pending = null; draw(); });
  }
  // Resolves once a frame with the current state is drawn and composited.
  function frameDone() {
    draw();
    gl.finish();
    return new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => r())));
  }

  // Renders one panel of `mode` into an offscreen target and reads it back.
  function offscreen(mode, float) {
    const size = state.size;
    if (float && !gl.getExtension('EXT_color_buffer_float')) return null;
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texImage2D(gl.TEXTURE_2D, 0, float ? gl.RGBA32F : gl.RGBA8, size, size, 0, gl.RGBA,
      float ? gl.FLOAT : gl.UNSIGNED_BYTE, null);
    nearest(gl.TEXTURE_2D);
    const fb = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
    drawPanels([mode], mode);
    const out = float ? new Float32Array(size * size * 4) : new Uint8Array(size * size * 4);
    gl.readPixels(0, 0, size, size, gl.RGBA, float ? gl.FLOAT : gl.UNSIGNED_BYTE, out);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.deleteFramebuffer(fb);
    gl.deleteTexture(tex);
    return out;
  }

  // `btf render`'s automatic exposure: the 99th percentile of the lit pixels' brightest
  // channel maps to 1.
  function autoExposure() {
    const px = offscreen(5, true);
    if (!px) return state.exposure;
    const lit = [];
    for (let i = 0; i < px.length; i += 4) if (px[i] > 0) lit.push(px[i]);
    if (!lit.length) return 1;
    lit.sort((a, b) => a - b);
    return 1 / lit[Math.floor((lit.length - 1) * 99 / 100)];
  }

  // ---- the ABRDF of a texel -----------------------------------------------------------
  // values[view][light][channel] as `btf abrdf` prints them (the cosine divided out again
  // for files that carry the cosine flag), decoded from the same factors the GPU uses.
  function abrdf(file, x, y) {
    const m = materials[file];
    const M = m.meta;
    const tx = x - M.crop[0], ty = y - M.crop[1];
    if (tx < 0 || ty < 0 || tx >= M.width || ty >= M.height) throw new Error(`texel ${x},${y} is outside the loaded crop`);
    const get = m.half ? (a, i) => halfToFloat(a[i]) : (a, i) => a[i];
    const texels = M.width * M.height, pairs = M.lights * M.views, t = ty * M.width + tx;
    const values = [];
    for (let v = 0; v < M.views; v++) {
      const rowV = [];
      for (let l = 0; l < M.lights; l++) rowV.push(new Array(M.channels).fill(0));
      values.push(rowV);
    }
    for (let c = 0; c < M.channels; c++) {
      for (let k = 0; k < M.components; k++) {
        const layer = c * M.quads + (k >> 2), lane = k & 3;
        const tk = get(m.texVals, (layer * texels + t) * 4 + lane);
        for (let p = 0; p < pairs; p++) {
          values[Math.floor(p / M.lights)][p % M.lights][c] += tk * get(m.pairVals, (layer * pairs + p) * 4 + lane);
        }
      }
    }
    if (M.model11) {
      const Y = M.yuv_to_rgb;
      for (const r of values) r.forEach((d, l) => {
        const ye = Math.exp(d[0]);
        const yuv = [ye - M.epsilon, d[1] * ye, d[2] * ye];
        r[l] = Y.map((rowY) => rowY[0] * yuv[0] + rowY[1] * yuv[1] + rowY[2] * yuv[2]);
      });
    }
    const shown = values.map((r) => r.map((c) => c.slice()));
    if (M.cosine) {
      for (const r of values) r.forEach((c, l) => {
        const z = M.light_cosines[l];
        if (z > 0) c.forEach((_, k) => { c[k] /= z; });
      });
    }
    showAbrdf(file, [x, y], shown);
    return { file, texel: [x, y], channels: M.channel_names, values };
  }

  function showAbrdf(file, texel, shown) {
    const M = materials[file].meta;
    const cv = $('abrdf');
    cv.width = M.lights;
    cv.height = M.views;
    cv.style.height = `${302 * M.views / M.lights}px`;
    const ctx = cv.getContext('2d');
    const img = ctx.createImageData(M.lights, M.views);
    const enc = (x) => {
      x = Math.min(1, Math.max(0, x));
      return Math.round(255 * (x <= 0.0031308 ? 12.92 * x : Math.min(1, 1.055 * x ** (1 / 2.4) - 0.055)));
    };
    for (let v = 0; v < M.views; v++) {
      for (let l = 0; l < M.lights; l++) {
        const c = shown[v][l], o = (v * M.lights + l) * 4;
        for (let k = 0; k < 3; k++) img.data[o + k] = enc(c[M.channels === 1 ? 0 : k] * state.exposure);
        img.data[o + 3] = 255;
      }
    }
    ctx.putImageData(img, 0, 0);
    $('abrdf-info').textContent = `${files[file].name}, texel ${texel[0]},${texel[1]}: ` +
      `${M.lights} lights → across, ${M.views} views ↓ down (exposure as the panels)`;
  }

  // The texel under canvas pixel (px, py) (CSS pixels from the top-left), or null.
  function pick(px, py) {
    const list = panels();
    const dpr = devicePixelRatio, size = state.size;
    const X = Math.floor(px * dpr), Y = Math.floor(py * dpr);
    const panel = Math.min(list.length - 1, Math.floor(X / size));
    const file = list[panel] === 1 ? 1 : 0;
    const data = offscreen(file === 1 ? 4 : 3, false);
    const o = ((size - 1 - Y) * size + (X - panel * size)) * 4;
    const tx = data[o] + 256 * data[o + 1] - 1, ty = data[o + 2] + 256 * data[o + 3] - 1;
    draw();
    if (tx < 0 || ty < 0) return null;
    const M = materials[file].meta;
    return abrdf(file, tx + M.crop[0], ty + M.crop[1]);
  }

  // ---- widgets ------------------------------------------------------------------------
  // The parabolic disk: (θ, φ) ↔ (x, y)/(1 + z), +x right, +y up.
  function toDisk(theta, phi) {
    const d = dirVec(theta, phi);
    return [d[0] / (1 + d[2]), d[1] / (1 + d[2])];
  }
  function fromDisk(a, b) {
    let r2 = a * a + b * b;
    if (r2 > 1) { const r = Math.sqrt(r2); a /= r; b /= r; r2 = 1; }
    const z = (1 - r2) / (1 + r2);
    const x = 2 * a / (1 + r2), y = 2 * b / (1 + r2);
    return [Math.acos(Math.min(1, z)) * 180 / Math.PI, Math.atan2(y, x) * 180 / Math.PI];
  }
  function drawDisk(id, dirs, value) {
    const cv = $(id), ctx = cv.getContext('2d'), R = cv.width / 2 - 6, c = cv.width / 2;
    ctx.clearRect(0, 0, cv.width, cv.height);
    ctx.strokeStyle = '#666';
    ctx.beginPath(); ctx.arc(c, c, R, 0, 2 * Math.PI); ctx.stroke();
    ctx.fillStyle = '#888';
    for (const [t, p] of dirs || []) {
      const [x, y] = toDisk(t, p);
      ctx.fillRect(c + x * R - 1, c - y * R - 1, 2, 2);
    }
    const [x, y] = toDisk(value[0], value[1]);
    ctx.fillStyle = '#fc3';
    ctx.beginPath(); ctx.arc(c + x * R, c - y * R, 5, 0, 2 * Math.PI); ctx.fill();
  }
  function drawWidgets() {
    const M = materials[0].meta;
    drawDisk('light-disk', M.light_directions, state.light);
    drawDisk('view-disk', M.view_directions, state.camera);
    const fmt = (d) => `${d[0].toFixed(1)}°, ${d[1].toFixed(1)}°`;
    $('light-val').textContent = fmt(state.light);
    $('view-val').textContent = fmt(state.camera);
    $('exposure-val').textContent = `×${state.exposure.toPrecision(4)}`;
  }
  function diskDrag(id, key) {
    const cv = $(id);
    let down = false;
    const at = (e) => {
      const r = cv.getBoundingClientRect(), R = r.width / 2 - 6 * r.width / cv.width;
      state[key] = fromDisk((e.clientX - r.left - r.width / 2) / R, -(e.clientY - r.top - r.height / 2) / R);
      redraw();
    };
    cv.addEventListener('pointerdown', (e) => { down = true; cv.setPointerCapture(e.pointerId); at(e); });
    cv.addEventListener('pointermove', (e) => { if (down) at(e); });
    cv.addEventListener('pointerup', () => { down = false; });
  }
  function drawColorbar() {
    const show = materials.length > 1 && state.layout === 'diff';
    $('colorbar-box').style.display = show ? 'block' : 'none';
    if (!show) return;
    const cv = $('colorbar'), ctx = cv.getContext('2d');
    for (let i = 0; i < cv.width; i++) {
      const x = i / (cv.width - 1);
      const c = [3 * x, 3 * x - 1, 3 * x - 2].map((v) => Math.round(255 * Math.min(1, Math.max(0, v))));
      ctx.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`;
      ctx.fillRect(i, 0, 1, cv.height);
    }
    // The ramp's 1 is a mean channel difference of 1/(N·exposure) in linear units.
    $('cb-hi').textContent = `${(1 / (state.diffScale * state.exposure)).toPrecision(3)} (linear, mean of R, G, B)`;
  }

  function syncControls() {
    $('shape').value = state.shape;
    $('tiling').value = state.tiling;
    $('size').value = state.size;
    $('exposure').value = Math.log2(state.exposure);
    $('layout').value = state.layout;
    $('diff-scale').value = state.diffScale;
    $('toggle').textContent = state.showB ? 'show A' : 'show B';
  }

  function wire() {
    diskDrag('light-disk', 'light');
    diskDrag('view-disk', 'camera');
    const on = (id, ev, f) => $(id).addEventListener(ev, () => { f($(id).value); syncControls(); redraw(); });
    on('shape', 'change', (v) => { state.shape = v; });
    on('tiling', 'change', (v) => { state.tiling = Math.max(0.01, Number(v)); });
    on('size', 'change', (v) => { state.size = Math.max(16, Math.min(4096, Math.round(Number(v)))); });
    on('exposure', 'input', (v) => { state.exposure = 2 ** Number(v); });
    on('layout', 'change', (v) => { state.layout = v; });
    on('diff-scale', 'change', (v) => { state.diffScale = Math.max(1, Number(v)); });
    $('toggle').addEventListener('click', () => { state.showB = !state.showB; syncControls(); redraw(); });
    $('auto').addEventListener('click', () => { state.exposure = autoExposure(); syncControls(); redraw(); });
    $('reload').addEventListener('click', () => start().catch((e) => status(e.message, true)));
    // Orbit by dragging; a click without a drag picks the texel.
    let drag = null;
    canvas.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, moved: false, cam: state.camera.slice() };
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
      if (drag.moved) {
        state.camera = [Math.min(179, Math.max(0, drag.cam[0] - 0.4 * dy)), drag.cam[1] - 0.4 * dx];
        redraw();
      }
    });
    canvas.addEventListener('pointerup', (e) => {
      if (drag && !drag.moved) {
        const r = canvas.getBoundingClientRect();
        pick(e.clientX - r.left, e.clientY - r.top);
      }
      drag = null;
    });
    canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      state.distance = Math.min(50, Math.max(1.2, state.distance * Math.exp(e.deltaY * 0.001)));
      redraw();
    }, { passive: false });
  }

  async function start() {
    materials.length = 0;
    timing = { start: performance.now(), firstFrameMs: null };
    for (let i = 0; i < files.length; i++) await load(i);
    const M = materials[0].meta;
    const sizes = materials.map((m) => `${m.meta.width}×${m.meta.height} texels (crop ${m.meta.crop.join(',')} of ` +
      `${m.meta.file_size.join('×')}), ${m.meta.lights}×${m.meta.views} directions, ` +
      `${m.meta.components} of ${m.meta.rank} components per channel (${m.meta.source}, ${m.meta.precision})`);
    $('files').innerHTML = '';
    sizes.forEach((s, i) => {
      const d = document.createElement('div');
      d.textContent = `${'AB'[i]}: ${files[i].name}: ${s}`;
      $('files').appendChild(d);
    });
    $('components').value = M.components;
    $('crop').value = M.crop.join(',');
    $('compare').style.display = materials.length > 1 ? '' : 'none';
    bar(1);
    status('ready: drag to orbit, wheel to zoom, click a texel for its ABRDF');
    if (!params.has('exposure')) state.exposure = autoExposure();
    syncControls();
    draw();
  }

  async function init() {
    if (!gl) throw new Error('this browser has no WebGL2');
    program = compile();
    files = (await (await fetchChecked('/api/files')).json()).files;
    const f = files[0];
    $('components').value = params.get('components') || f.default_components;
    $('precision').value = params.get('precision') || 'f16';
    $('crop').value = params.get('crop') || f.default_crop.join(',');
    for (const k of ['exposure', 'size', 'tiling', 'diffScale', 'distance', 'fov']) {
      if (params.has(k)) state[k] = Number(params.get(k));
    }
    if (params.has('shape')) state.shape = params.get('shape');
    if (params.has('layout')) state.layout = params.get('layout');
    wire();
    await start();
  }

  // The page's API, for scripts and the browser test.
  const ready = init().catch((e) => { status(`error: ${e.message}`, true); throw e; });
  window.btfViewer = {
    ready,
    /** Sets any of the state's fields; resolves once the frame is on screen. */
    async set(changes) {
      await ready;
      Object.assign(state, changes);
      syncControls();
      await frameDone();
      return JSON.parse(JSON.stringify(state));
    },
    state: () => JSON.parse(JSON.stringify(state)),
    meta: (file) => materials[file].meta,
    timing: () => ({ ...timing }),
    /** The ABRDF of file texel (x, y) (full-file coordinates), as `btf abrdf --json`. */
    abrdf: async (file, x, y) => { await ready; return abrdf(file, x, y); },
    /** The texel under canvas pixel (x, y) and its ABRDF. */
    pick: async (x, y) => { await ready; return pick(x, y); },
    /** Mean milliseconds per frame over `n` frames, each finished on the GPU. */
    async frameTime(n) {
      await ready;
      const px = new Uint8Array(4);
      draw();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
      const t0 = performance.now();
      for (let i = 0; i < n; i++) {
        drawPanels(panels());
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
      }
      return (performance.now() - t0) / n;
    },
  };
})();
