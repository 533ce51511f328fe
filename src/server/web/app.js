// Prot2Prot page: choose a view of a structure and render it.
// Uses only the public API: /v1/styles, /v1/atoms (the drag preview's
// atoms, once per structure and frame) and /v1/render. The preview is drawn
// here, with the projection constants the service sends, so dragging costs
// no request; the neural render follows after IDLE_MS without input.
"use strict";

const IDLE_MS = 500;
// Larger structures are previewed with every n-th atom (the original page
// drew at most 10,000 circles).
const PREVIEW_MAX_ATOMS = 60000;
const PREVIEW_MAX_PX = 512;
const ROTATE_PER_WIDTH = Math.PI; // a drag across the whole image turns 180°
const KEY_STEP_DEG = 5;
const ZOOM_STEP = 1.1;
// Display colours of the preview (CPK-like; the render's look comes from the model).
const PREVIEW_COLORS = {
  C: [144, 144, 144], N: [48, 80, 248], O: [255, 13, 13], S: [255, 200, 50],
  P: [255, 128, 0], H: [235, 235, 235], D: [235, 235, 235], SE: [255, 161, 0],
  FE: [224, 102, 51], ZN: [125, 128, 176], MG: [138, 255, 0], CA: [61, 255, 0],
  CL: [31, 240, 31], NA: [171, 92, 242], K: [143, 64, 212],
};
const OTHER_COLOR = [255, 20, 147];

const $ = (id) => document.getElementById(id);
const ui = {
  form: $("load-form"), pdbId: $("pdb-id"), example: $("example"), file: $("file"),
  waters: $("waters"), hydrogens: $("hydrogens"), hetero: $("hetero"),
  chainsRow: $("chains-row"), chains: $("chains"), chainsAll: $("chains-all"),
  frameRow: $("frame-row"), frame: $("frame"), frameOut: $("frame-out"),
  style: $("style"), size: $("size"), colorMode: $("color-mode"), color: $("color"),
  transparent: $("transparent"),
  blend: $("blend"), strength: $("strength"), strengthOut: $("strength-out"),
  preview: $("preview"), render: $("render"), fit: $("fit"), save: $("save"),
  copyLink: $("copy-link"), viewport: $("viewport"), applyViewport: $("apply-viewport"),
  copyViewport: $("copy-viewport"), stage: $("stage"), canvas: $("canvas"), image: $("image"),
  busy: $("busy"), status: $("status"), error: $("error"),
  animKind: $("anim-kind"), animFrames: $("anim-frames"), animFormat: $("anim-format"),
  animate: $("animate"), animProgress: $("anim-progress"), animSave: $("anim-save"),
  accessSet: $("access-set"), apiKey: $("api-key"), useKey: $("use-key"),
};

const state = {
  source: null, // {kind: "id", id} | {kind: "file", file}
  atoms: null, // the /v1/atoms answer, with typed arrays
  frames: 1,
  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
  dist: 150,
  pan: { x: 0, y: 0 },
  styles: [],
  renders: 0,
  inflight: null,
  idleTimer: null,
  imageUrl: null,
  animUrl: null,
  blend: 8, // the service's default blend (from /v1/styles)
  linkChains: null, // chains named by a permalink, applied once its structure loads
};

// ---------- small helpers ----------

function setStatus(text) { ui.status.textContent = text; }

function showError(text) {
  ui.error.textContent = text;
  ui.error.hidden = !text;
  if (text) document.body.dataset.state = "error";
}

async function problemText(resp) {
  try {
    const p = await resp.json();
    if (p && p.title) return p.detail ? `${p.title}: ${p.detail}` : p.title;
  } catch (_) { /* not problem+json */ }
  return `${resp.status} ${resp.statusText}`;
}

function matMul(a, b) {
  const r = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
  for (let i = 0; i < 3; i++)
    for (let j = 0; j < 3; j++)
      r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
  return r;
}

function rotX(t) { const c = Math.cos(t), s = Math.sin(t); return [[1, 0, 0], [0, c, -s], [0, s, c]]; }
function rotY(t) { const c = Math.cos(t), s = Math.sin(t); return [[c, 0, s], [0, 1, 0], [-s, 0, c]]; }

// Keeps R a rotation after many small drags (Gram–Schmidt on the rows).
function orthonormalize(m) {
  const norm = (v) => { const l = Math.hypot(v[0], v[1], v[2]) || 1; return v.map((x) => x / l); };
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const x = norm(m[0]);
  const y0 = m[1].map((v, i) => v - dot(m[1], x) * x[i]);
  const y = norm(y0);
  const z = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
  return [x, y, z];
}

function clampDist(d) {
  const [lo, hi] = state.atoms ? state.atoms.camera.dist_range : [1, 5000];
  return Math.min(hi, Math.max(lo, d));
}

function viewportSpec(fit) {
  const v = { dist: state.dist, rotation: state.rotation };
  if (state.pan.x !== 0 || state.pan.y !== 0) v.pan = { x: state.pan.x, y: state.pan.y };
  if (fit) { delete v.dist; v.fit = true; }
  return v;
}

function filterOptions() {
  const o = {
    waters: ui.waters.checked,
    hydrogens: ui.hydrogens.checked,
    hetero: ui.hetero.checked,
    frame: Number(ui.frame.value),
  };
  const chains = selectedChains();
  if (chains) o.chains = chains;
  return o;
}

// The chain boxes: every chain of the structure (from its unfiltered load);
// all ticked means no chain filter.
function chainBoxes() { return [...ui.chains.querySelectorAll("input")]; }

function selectedChains() {
  const boxes = chainBoxes();
  if (!boxes.length || boxes.every((b) => b.checked)) return null;
  return boxes.filter((b) => b.checked).map((b) => b.value);
}

function fillChains(ids, keep) {
  ui.chains.replaceChildren(...ids.map((id) => {
    const label = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.value = id;
    box.checked = !keep || keep.includes(id);
    box.addEventListener("change", () => {
      if (!selectedChains() || selectedChains().length) reloadAtoms();
      else { box.checked = true; setStatus("At least one chain stays selected."); }
    });
    label.append(box, ` ${id}`);
    return label;
  }));
  ui.chainsRow.hidden = ids.length < 2;
}

function renderOptions(fit) {
  const o = filterOptions();
  o.style = ui.style.value;
  o.size = Number(ui.size.value);
  o.format = "png"; // explicit: "Save PNG", whatever the browser's Accept prefers
  o.viewport = viewportSpec(fit);
  if (ui.colorMode.value !== "none") {
    if (ui.colorMode.value === "single") o.color = ui.color.value;
    else o.color_by = "chain";
    o.color_strength = Number(ui.strength.value);
    o.color_blend = ui.blend.checked ? state.blend : 0;
  }
  if (ui.transparent.checked) o.background = "transparent";
  return o;
}

// A request for the current structure: JSON with the ID, or multipart with
// the file and the options as a JSON part (as curl would send them).
function structureRequest(path, options, signal) {
  if (state.source.kind === "id") {
    return api(path, {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ pdb_id: state.source.id, ...options }),
      signal,
    });
  }
  const body = new FormData();
  body.append("structure", state.source.file, state.source.file.name);
  body.append("options", new Blob([JSON.stringify(options)], { type: "application/json" }));
  return api(path, { method: "POST", body, signal });
}

// Every API call: with the key the user gave when the service asked for
// one (kept for this browser tab only).
const KEY_STORE = "prot2prot-api-key";

async function api(path, init = {}) {
  const key = sessionStorage.getItem(KEY_STORE);
  const headers = new Headers(init.headers || {});
  if (key) headers.set("Authorization", `Bearer ${key}`);
  const resp = await fetch(path, { ...init, headers });
  if (resp.status === 401 || resp.status === 403) {
    ui.accessSet.hidden = false;
    ui.apiKey.focus();
  }
  return resp;
}

function baseName() {
  if (!state.source) return "prot2prot";
  const raw = state.source.kind === "id" ? state.source.id : state.source.file.name;
  return raw.toLowerCase().replace(/\.(gz)$/, "").replace(/\.(pdb|ent|cif|mmcif|bcif)$/, "")
    .replace(/[^a-z0-9_-]+/g, "_") || "structure";
}

// ---------- styles ----------

async function loadStyles() {
  const resp = await api("/v1/styles");
  if (!resp.ok) throw new Error(await problemText(resp));
  const s = await resp.json();
  state.styles = s.styles;
  if (s.colorize && s.colorize.color_blend) state.blend = s.colorize.color_blend.default;
  ui.style.replaceChildren(...s.styles.map((st) => new Option(st.display_name || st.style, st.style)));
  if (!s.styles.length) showError("The service has no models installed (see /readyz).");
}

function fillSizes(preferred) {
  const st = state.styles.find((s) => s.style === ui.style.value);
  const sizes = st ? st.sizes : [];
  ui.size.replaceChildren(...sizes.map((n) => new Option(`${n} × ${n}`, String(n))));
  const want = String(preferred || 512);
  if (sizes.map(String).includes(want)) ui.size.value = want;
}

// ---------- atoms and the preview ----------

async function loadAtoms() {
  const resp = await structureRequest("/v1/atoms", filterOptions());
  if (!resp.ok) throw new Error(await problemText(resp));
  const a = await resp.json();
  const stride = Math.max(1, Math.ceil(a.atoms / PREVIEW_MAX_ATOMS));
  const n = Math.ceil(a.atoms / stride);
  const xyz = new Float32Array(n * 3);
  const radius = new Float32Array(n);
  const rgb = new Uint8Array(n * 3);
  for (let k = 0, i = 0; i < a.atoms; i += stride, k++) {
    xyz[3 * k] = a.xyz[3 * i]; xyz[3 * k + 1] = a.xyz[3 * i + 1]; xyz[3 * k + 2] = a.xyz[3 * i + 2];
    const e = a.element[i];
    radius[k] = a.radii[e];
    const c = PREVIEW_COLORS[a.elements[e].toUpperCase()] || OTHER_COLOR;
    rgb[3 * k] = c[0]; rgb[3 * k + 1] = c[1]; rgb[3 * k + 2] = c[2];
  }
  state.atoms = { ...a, n, stride, xyzF: xyz, radius, rgb, order: new Uint32Array(n), q: new Float32Array(n * 3) };
  state.frames = a.frames;
  ui.frameRow.hidden = a.frames < 2;
  ui.frame.max = String(Math.max(0, a.frames - 1));
  ui.frameOut.textContent = `${a.frame + 1} / ${a.frames}`;
}

let previewBuf = null;

// Draws the atoms as shaded discs with the sketch's projection (pinhole at
// the origin, focal length scaled from 1024 px, nearest atom pushed back to
// closest_z), nearest first into a depth-tested buffer.
function drawPreview() {
  const a = state.atoms;
  if (!a) return;
  const size = Math.min(Number(ui.size.value) || 512, PREVIEW_MAX_PX);
  const cv = ui.canvas;
  if (cv.width !== size) { cv.width = size; cv.height = size; }
  const ctx = cv.getContext("2d");
  if (!previewBuf || previewBuf.width !== size) {
    previewBuf = { width: size, img: ctx.createImageData(size, size), depth: new Float32Array(size * size) };
  }
  const { img, depth } = previewBuf;
  const px = new Uint32Array(img.data.buffer);
  px.fill(0xffffffff);
  depth.fill(Infinity);
  const f = (a.camera.focal_px_at_1024 * size) / 1024;
  const c = size / 2;
  const R = state.rotation;
  const q = a.q, xyz = a.xyzF, n = a.n;
  let zMin = Infinity, zMax = -Infinity;
  for (let i = 0; i < n; i++) {
    const x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    const qz = R[2][0] * x + R[2][1] * y + R[2][2] * z + state.dist;
    q[3 * i] = R[0][0] * x + R[0][1] * y + R[0][2] * z + state.pan.x;
    q[3 * i + 1] = R[1][0] * x + R[1][1] * y + R[1][2] * z - state.pan.y;
    q[3 * i + 2] = qz;
    if (qz < zMin) zMin = qz;
    if (qz > zMax) zMax = qz;
  }
  const push = zMin < a.camera.closest_z ? a.camera.closest_z - zMin : 0;
  const order = a.order;
  for (let i = 0; i < n; i++) order[i] = i;
  order.sort((i, j) => q[3 * i + 2] - q[3 * j + 2]);
  const span = Math.max(1e-3, zMax - zMin);
  for (let k = 0; k < n; k++) {
    const i = order[k];
    const z = q[3 * i + 2] + push;
    const u = (q[3 * i] / z) * f + c, v = (q[3 * i + 1] / z) * f + c;
    const r = (a.radius[i] / z) * f;
    if (u < -r || u > size + r || v < -r || v > size + r) continue;
    const fog = 1 - 0.55 * ((z - push - zMin) / span);
    const cr = a.rgb[3 * i] * fog, cg = a.rgb[3 * i + 1] * fog, cb = a.rgb[3 * i + 2] * fog;
    const x0 = Math.max(0, Math.floor(u - r)), x1 = Math.min(size - 1, Math.ceil(u + r));
    const y0 = Math.max(0, Math.floor(v - r)), y1 = Math.min(size - 1, Math.ceil(v + r));
    const r2 = r * r;
    for (let yy = y0; yy <= y1; yy++) {
      const dy = yy + 0.5 - v;
      const row = yy * size;
      for (let xx = x0; xx <= x1; xx++) {
        const dx = xx + 0.5 - u;
        const d2 = dx * dx + dy * dy;
        if (d2 > r2 || depth[row + xx] <= z) continue;
        depth[row + xx] = z;
        const shade = 0.45 + 0.55 * Math.sqrt(1 - d2 / r2);
        // ImageData is RGBA in memory: little-endian 0xAABBGGRR.
        px[row + xx] = 0xff000000 | ((cb * shade) << 16) | ((cg * shade) << 8) | (cr * shade);
      }
    }
  }
  ctx.putImageData(img, 0, 0);
}

function showPreview() {
  ui.image.hidden = true;
  drawPreview();
}

// ---------- rendering ----------

function scheduleRender() {
  clearTimeout(state.idleTimer);
  state.idleTimer = setTimeout(() => render(false), IDLE_MS);
}

function applyViewportJson(v) {
  if (Array.isArray(v.rotation)) state.rotation = v.rotation;
  if (typeof v.dist === "number") state.dist = v.dist;
  state.pan = v.pan ? { x: v.pan.x || 0, y: v.pan.y || 0 } : { x: 0, y: 0 };
}

async function render(fit) {
  if (!state.source || !ui.style.value) return;
  clearTimeout(state.idleTimer);
  if (state.inflight) state.inflight.abort();
  const ctrl = new AbortController();
  state.inflight = ctrl;
  document.body.dataset.state = "rendering";
  ui.busy.hidden = false;
  showError("");
  const t0 = performance.now();
  try {
    const resp = await structureRequest("/v1/render", renderOptions(fit), ctrl.signal);
    if (!resp.ok) throw new Error(await problemText(resp));
    const blob = await resp.blob();
    const vp = resp.headers.get("X-Viewport");
    if (vp) {
      applyViewportJson(JSON.parse(vp));
      ui.viewport.value = vp;
    }
    if (state.imageUrl) URL.revokeObjectURL(state.imageUrl);
    state.imageUrl = URL.createObjectURL(blob);
    await new Promise((ok, fail) => {
      ui.image.onload = ok;
      ui.image.onerror = () => fail(new Error("the service answered an image the browser cannot show"));
      ui.image.src = state.imageUrl;
    });
    ui.image.hidden = false;
    ui.stage.classList.toggle("checker", ui.transparent.checked);
    // Under a transparent render the checkerboard shows, not the preview.
    if (ui.transparent.checked) ui.canvas.getContext("2d").clearRect(0, 0, ui.canvas.width, ui.canvas.height);
    else drawPreview(); // the preview under the image matches it (the fitted distance)
    const server = Number(resp.headers.get("X-Render-Time-Ms"));
    const total = (performance.now() - t0) / 1000;
    const model = resp.headers.get("X-Model-Id") || "";
    const off = Number(resp.headers.get("X-Atoms-Off-Canvas") || 0);
    setStatus(`Render time: ${total.toFixed(2)} s (service ${server.toFixed(0)} ms, ${model})` +
      (off ? ` · ${off} atoms off canvas` : ""));
    const name = `${baseName()}-${ui.style.value}-${ui.size.value}.png`;
    ui.save.href = state.imageUrl;
    ui.save.download = name;
    ui.save.setAttribute("aria-disabled", "false");
    state.renders += 1;
    document.body.dataset.renders = String(state.renders);
    document.body.dataset.state = "rendered";
    updatePermalink();
  } catch (e) {
    if (e.name === "AbortError") return;
    showError(e.message || String(e));
    setStatus("");
  } finally {
    if (state.inflight === ctrl) {
      state.inflight = null;
      ui.busy.hidden = true;
    }
  }
}

// ---------- animations (a job: submit, poll, download) ----------

const ANIM_POLL_MS = 300;

async function animate() {
  if (!state.source) { showError("Load a structure first."); return; }
  const options = renderOptions(false);
  delete options.frame; // multi-model files are played through by the job
  options.animation = { kind: ui.animKind.value, frames: Number(ui.animFrames.value) };
  options.format = ui.animFormat.value;
  showError("");
  ui.animSave.hidden = true;
  ui.animate.disabled = true;
  ui.animProgress.hidden = false;
  ui.animProgress.value = 0;
  try {
    let resp = await structureRequest("/v1/animations", options);
    if (resp.status !== 202) throw new Error(await problemText(resp));
    const where = resp.headers.get("Location");
    let job = await resp.json();
    while (job.state === "queued" || job.state === "running") {
      ui.animProgress.max = job.frames_total;
      ui.animProgress.value = job.frames_done;
      setStatus(`Animation: ${job.frames_done} / ${job.frames_total} frames` +
        (job.eta_s != null ? `, about ${Math.ceil(job.eta_s)} s left` : ""));
      await new Promise((ok) => setTimeout(ok, ANIM_POLL_MS));
      resp = await api(where);
      if (!resp.ok) throw new Error(await problemText(resp));
      job = await resp.json();
    }
    if (job.state !== "done") throw new Error(`Animation ${job.state}: ${job.error || ""}`);
    ui.animProgress.value = ui.animProgress.max;
    const ext = { gif: "gif", apng: "png", mp4: "mp4" }[options.format];
    resp = await api(job.result);
    if (!resp.ok) throw new Error(await problemText(resp));
    if (state.animUrl) URL.revokeObjectURL(state.animUrl);
    state.animUrl = URL.createObjectURL(await resp.blob());
    ui.animSave.href = state.animUrl;
    ui.animSave.download = `${baseName()}-${ui.style.value}-${options.animation.kind}.${ext}`;
    ui.animSave.hidden = false;
    setStatus(`Animation ready: ${job.frames_total} frames in ${job.elapsed_s.toFixed(1)} s.`);
  } catch (e) {
    showError(e.message || String(e));
  } finally {
    ui.animate.disabled = false;
  }
}

// ---------- loading a structure ----------

async function loadSource(source, viewport) {
  state.source = source;
  showError("");
  document.body.dataset.state = "loading";
  setStatus(source.kind === "id" ? `Loading ${source.id}…` : `Reading ${source.file.name}…`);
  try {
    ui.frame.value = "0";
    const keep = selectedChains() || state.linkChains;
    state.linkChains = null;
    ui.chains.replaceChildren(); // learn the chains from the unfiltered load
    await loadAtoms();
    fillChains(state.atoms.chains, keep);
    if (keep) await loadAtoms();
  } catch (e) {
    state.atoms = null;
    showError(e.message || String(e));
    setStatus("");
    return;
  }
  const a = state.atoms;
  setStatus(`${a.source}: ${a.atoms} atoms` + (a.frames > 1 ? `, ${a.frames} models` : "") +
    (a.stride > 1 ? ` (preview draws 1 in ${a.stride})` : "") + ". Rendering…");
  if (viewport) {
    applyViewportJson(viewport);
    showPreview();
    await render(!!viewport.fit);
  } else {
    state.rotation = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
    state.pan = { x: 0, y: 0 };
    await render(true);
  }
}

async function reloadAtoms() {
  if (!state.source) return;
  try {
    await loadAtoms();
    showPreview();
    scheduleRender();
  } catch (e) {
    showError(e.message || String(e));
  }
}

// ---------- permalink ----------

function updatePermalink() {
  const p = new URLSearchParams();
  if (state.source && state.source.kind === "id") p.set("pdb_id", state.source.id);
  p.set("style", ui.style.value);
  p.set("size", ui.size.value);
  p.set("viewport", JSON.stringify(viewportSpec(false)));
  if (ui.colorMode.value !== "none") {
    if (ui.colorMode.value === "single") p.set("color", ui.color.value);
    else p.set("color_by", "chain");
    p.set("color_strength", ui.strength.value);
    if (!ui.blend.checked) p.set("color_blend", "0");
  }
  if (ui.transparent.checked) p.set("background", "transparent");
  for (const k of ["waters", "hydrogens", "hetero"]) {
    if (ui[k].checked !== ui[k].defaultChecked) p.set(k, String(ui[k].checked));
  }
  const chains = selectedChains();
  if (chains) p.set("chains", chains.join(","));
  if (Number(ui.frame.value)) p.set("frame", ui.frame.value);
  history.replaceState(null, "", `?${p}`);
}

function readPermalink() {
  const p = new URLSearchParams(location.search);
  if (p.has("style") && [...ui.style.options].some((o) => o.value === p.get("style"))) {
    ui.style.value = p.get("style");
  }
  fillSizes(p.get("size"));
  if (p.has("color") || p.get("color_by") === "chain") {
    ui.colorMode.value = p.has("color") ? "single" : "chain";
    if (p.has("color")) ui.color.value = p.get("color");
    if (p.has("color_strength")) ui.strength.value = p.get("color_strength");
    ui.blend.checked = p.get("color_blend") !== "0";
  }
  ui.transparent.checked = p.get("background") === "transparent";
  for (const k of ["waters", "hydrogens", "hetero"]) {
    if (p.has(k)) ui[k].checked = p.get(k) === "true";
  }
  if (p.has("chains")) state.linkChains = p.get("chains").split(",").filter(Boolean);
  if (p.has("frame")) ui.frame.value = p.get("frame");
  ui.strengthOut.textContent = Number(ui.strength.value).toFixed(2);
  let viewport = null;
  if (p.has("viewport")) {
    try { viewport = JSON.parse(p.get("viewport")); } catch (_) { showError("The link's viewport is not JSON; fitting instead."); }
  }
  if (p.has("pdb_id")) {
    ui.pdbId.value = p.get("pdb_id");
    const frame = ui.frame.value;
    loadSource({ kind: "id", id: p.get("pdb_id") }, viewport).then(() => {
      if (Number(frame)) { ui.frame.value = frame; reloadAtoms(); }
    });
  }
}

// ---------- interaction ----------

function rotateBy(dxPx, dyPx) {
  const w = ui.canvas.clientWidth || 1;
  const k = ROTATE_PER_WIDTH / w;
  // Camera axes: x right, y down, z into the screen. Dragging right turns
  // the near side right (about y), dragging down turns it down (about x).
  state.rotation = orthonormalize(matMul(matMul(rotX(dyPx * k), rotY(-dxPx * k)), state.rotation));
}

function panBy(dxPx, dyPx) {
  const w = ui.canvas.clientWidth || 1;
  const fCss = ((state.atoms ? state.atoms.camera.focal_px_at_1024 : 1418.5) * w) / 1024;
  state.pan = { x: state.pan.x + (dxPx * state.dist) / fCss, y: state.pan.y - (dyPx * state.dist) / fCss };
}

function zoomBy(factor) { state.dist = clampDist(state.dist * factor); }

function moved() {
  if (!state.atoms) return;
  showPreview();
  scheduleRender();
}

const pointers = new Map();
let lastPinch = null;

ui.canvas.addEventListener("pointerdown", (e) => {
  ui.canvas.setPointerCapture(e.pointerId);
  pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
  lastPinch = null;
});
ui.canvas.addEventListener("pointermove", (e) => {
  const prev = pointers.get(e.pointerId);
  if (!prev || !state.atoms) return;
  const cur = { x: e.clientX, y: e.clientY };
  pointers.set(e.pointerId, cur);
  if (pointers.size === 2) {
    const [p1, p2] = [...pointers.values()];
    const pinch = { d: Math.hypot(p1.x - p2.x, p1.y - p2.y), mx: (p1.x + p2.x) / 2, my: (p1.y + p2.y) / 2 };
    if (lastPinch) {
      if (pinch.d > 0) zoomBy(lastPinch.d / pinch.d);
      panBy(pinch.mx - lastPinch.mx, pinch.my - lastPinch.my);
    }
    lastPinch = pinch;
  } else if (e.shiftKey) {
    panBy(cur.x - prev.x, cur.y - prev.y);
  } else {
    rotateBy(cur.x - prev.x, cur.y - prev.y);
  }
  moved();
});
for (const ev of ["pointerup", "pointercancel"]) {
  ui.canvas.addEventListener(ev, (e) => { pointers.delete(e.pointerId); lastPinch = null; });
}
ui.canvas.addEventListener("wheel", (e) => {
  if (!state.atoms) return;
  e.preventDefault();
  zoomBy(Math.pow(ZOOM_STEP, e.deltaY / 100));
  moved();
}, { passive: false });
ui.canvas.addEventListener("keydown", (e) => {
  if (!state.atoms) return;
  const step = ((KEY_STEP_DEG * Math.PI) / 180) * (ui.canvas.clientWidth / ROTATE_PER_WIDTH);
  const arrows = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
  if (arrows[e.key]) {
    const [dx, dy] = arrows[e.key];
    if (e.shiftKey) panBy(dx * 10, dy * 10); else rotateBy(dx * step, dy * step);
    moved();
  } else if (e.key === "+" || e.key === "=") { zoomBy(1 / ZOOM_STEP); moved(); }
  else if (e.key === "-" || e.key === "_") { zoomBy(ZOOM_STEP); moved(); }
  else if (e.key === "Enter") { render(false); }
  else if (e.key === "f" || e.key === "F") { render(true); }
  else return;
  e.preventDefault();
});

ui.form.addEventListener("submit", (e) => {
  e.preventDefault();
  const id = ui.pdbId.value.trim();
  if (!id) { showError("Enter a PDB ID, e.g. 5IY4."); return; }
  loadSource({ kind: "id", id });
});
ui.example.addEventListener("click", () => { ui.pdbId.value = "5IY4"; loadSource({ kind: "id", id: "5IY4" }); });
ui.file.addEventListener("change", () => {
  const f = ui.file.files[0];
  if (f) loadSource({ kind: "file", file: f });
});
for (const el of [ui.waters, ui.hydrogens, ui.hetero]) el.addEventListener("change", reloadAtoms);
ui.chainsAll.addEventListener("click", () => {
  for (const b of chainBoxes()) b.checked = true;
  reloadAtoms();
});
ui.frame.addEventListener("input", () => { ui.frameOut.textContent = `${Number(ui.frame.value) + 1} / ${state.frames}`; });
ui.frame.addEventListener("change", reloadAtoms);
ui.style.addEventListener("change", () => { fillSizes(ui.size.value); if (state.atoms) render(false); });
ui.size.addEventListener("change", () => { if (state.atoms) { showPreview(); render(false); } });
for (const el of [ui.colorMode, ui.color, ui.blend, ui.strength, ui.transparent]) {
  el.addEventListener("change", () => { if (state.atoms) render(false); });
}
ui.strength.addEventListener("input", () => { ui.strengthOut.textContent = Number(ui.strength.value).toFixed(2); });
ui.preview.addEventListener("click", () => { clearTimeout(state.idleTimer); showPreview(); });
ui.render.addEventListener("click", () => render(false));
ui.fit.addEventListener("click", () => render(true));
ui.animate.addEventListener("click", animate);
ui.applyViewport.addEventListener("click", () => {
  try {
    const v = JSON.parse(ui.viewport.value);
    if (typeof v !== "object" || v === null) throw new Error("not an object");
    applyViewportJson(v);
    showPreview();
    render(!!v.fit);
  } catch (e) {
    showError(`Viewport: ${e.message}. Expected {"dist": 150, "rotation": [[1,0,0],[0,1,0],[0,0,1]]}.`);
  }
});
async function copyText(text, what) {
  try {
    await navigator.clipboard.writeText(text);
    setStatus(`${what} copied.`);
  } catch (_) {
    setStatus(`Copy failed; select the ${what.toLowerCase()} and copy it by hand.`);
  }
}
ui.copyViewport.addEventListener("click", () => copyText(ui.viewport.value, "Viewport"));
ui.copyLink.addEventListener("click", () => {
  if (state.source && state.source.kind === "file") {
    setStatus("Links carry a PDB ID, not an uploaded file: the link holds the view and look only.");
  }
  copyText(location.href, "Link");
});

// For scripts and the browser test: draws `frames` previews while turning
// and returns frames per second.
window.prot2prot = {
  benchPreview(frames) {
    const t0 = performance.now();
    for (let i = 0; i < frames; i++) { rotateBy(3, 1); drawPreview(); }
    return (frames * 1000) / (performance.now() - t0);
  },
  // Atoms the preview draws (after striding very large structures).
  atoms() { return state.atoms ? state.atoms.n : 0; },
};

function start() {
  loadStyles()
    .then(() => { fillSizes(); readPermalink(); })
    .catch((e) => showError(`Cannot load the styles: ${e.message}`));
}

ui.useKey.addEventListener("click", () => {
  const key = ui.apiKey.value.trim();
  if (key) sessionStorage.setItem(KEY_STORE, key); else sessionStorage.removeItem(KEY_STORE);
  ui.apiKey.value = "";
  showError("");
  start();
});

start();
