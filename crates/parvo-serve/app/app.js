// parvo explorer: the page of `parvo serve`. Plain JavaScript, no build
// step, no dependencies; every image comes from the server's API.
"use strict";

const $ = (id) => document.getElementById(id);
const tab = Math.random().toString(36).slice(2, 10);
const view = { az: 0, el: 0, zoom: 1, moved: false, split: 0.5 };
let scene = null;          // /api/scene of the current scene
let generation = 0;        // bumped by every change; stale work stops
const inflight = {};       // side -> AbortController
const urls = {};           // side -> object URL shown

function setStatus(msg) { $("status").textContent = msg; }

async function getJSON(url) {
  const r = await fetch(url);
  const body = await r.json();
  if (!r.ok) throw new Error(body.error || r.statusText);
  return body;
}

// ---------------------------------------------------------------- settings

function size() {
  const [w, h] = $("size").value.split("x").map(Number);
  return { w, h };
}

/// The render query of one side; `quick` is the low-resolution first frame.
function query(side, quick) {
  const { w, h } = size();
  const p = new URLSearchParams({ scene: $("scene").value });
  const k = quick ? 4 : 1;
  p.set("width", Math.max(1, Math.round(w / k)));
  p.set("height", Math.max(1, Math.round(h / k)));
  const spp = quick ? "1" : $("spp").value;
  if (spp) p.set("spp", spp);
  const filter = side === "b" ? $("filter_b").value : $("filter").value;
  if (filter) p.set("filter", filter);
  if ($("max_aniso").value) p.set("max_aniso", $("max_aniso").value);
  if (Number($("lod_bias").value) !== 0) p.set("lod_bias", $("lod_bias").value);
  if ($("shading").value) p.set("shading", $("shading").value);
  if ($("debug").value !== "off") p.set("debug", $("debug").value);
  if (view.moved) p.set("view", `${view.az.toFixed(1)},${view.el.toFixed(1)}`);
  if (view.zoom !== 1) p.set("zoom", view.zoom.toFixed(3));
  const boxes = [...document.querySelectorAll("#layers input")];
  if (boxes.some((b) => !b.checked)) {
    const on = boxes.filter((b) => b.checked).map((b) => b.value);
    p.set("layers", on.length ? on.join(",") : "none");
  }
  return p;
}

// ---------------------------------------------------------------- rendering

/// Renders one side; resolves to its timings, or null if superseded.
async function renderSide(side, quick, gen) {
  if (inflight[side]) inflight[side].abort();
  const ctl = new AbortController();
  inflight[side] = ctl;
  const q = query(side, quick);
  q.set("client", `${tab}-${side}`);
  const t0 = performance.now();
  let r;
  try {
    r = await fetch(`/api/render?${q}`, { signal: ctl.signal });
  } catch (e) {
    if (e.name === "AbortError") return null;
    throw e;
  }
  if (!r.ok) {
    const body = await r.json().catch(() => ({}));
    if (r.status === 409 || r.status === 503) return null; // superseded or busy
    throw new Error(body.error || r.statusText);
  }
  const blob = await r.blob();
  if (gen !== generation) return null;
  const img = $(side === "a" ? "img_a" : "img_b");
  if (urls[side]) URL.revokeObjectURL(urls[side]);
  urls[side] = URL.createObjectURL(blob);
  await new Promise((ok) => { img.onload = ok; img.onerror = ok; img.src = urls[side]; });
  img.dataset.full = quick ? "0" : "1";
  return { render: Number(r.headers.get("x-render-ms")), cached: r.headers.get("x-cache") === "hit", total: performance.now() - t0 };
}

/// A quick low-resolution frame of every side, then (unless `quickOnly`) the full one.
async function refresh(quickOnly) {
  const gen = ++generation;
  const sides = $("split").checked ? ["a", "b"] : ["a"];
  try {
    setStatus("rendering…");
    const quick = await Promise.all(sides.map((s) => renderSide(s, true, gen)));
    if (gen !== generation) return;
    showTiming(quick, true);
    if (quickOnly) { setStatus(""); return; }
    const full = await Promise.all(sides.map((s) => renderSide(s, false, gen)));
    if (gen !== generation || full.includes(null)) return;
    showTiming(full, false);
    setStatus("");
    if (sides.length === 2) compareSides(gen);
    else $("metrics").textContent = "";
  } catch (e) {
    if (gen === generation) setStatus(`error: ${e.message}`);
  }
}

function showTiming(t, quick) {
  if (t.includes(null)) return;
  const parts = t.map((x, i) => `${t.length > 1 ? (i ? "right " : "left ") : ""}${x.cached ? "cached" : `${x.render.toFixed(1)} ms render`}, ${x.total.toFixed(0)} ms round trip`);
  const { w, h } = size();
  $("timing").textContent = `${quick ? "preview" : `${w}×${h}`}: ${parts.join("; ")}`;
}

async function compareSides(gen) {
  const p = new URLSearchParams({ a: query("a", false).toString(), b: query("b", false).toString() });
  try {
    const c = await getJSON(`/api/compare?${p}`);
    if (gen !== generation) return;
    const db = (x) => (typeof x === "number" ? `${x.toFixed(2)} dB` : x);
    $("metrics").textContent = `right vs left: PSNR ${db(c.psnr_srgb)} (sRGB), ${db(c.psnr_linear)} (linear), SSIM ${c.ssim == null ? "–" : c.ssim.toFixed(4)}`;
  } catch (e) {
    $("metrics").textContent = `compare: ${e.message}`;
  }
}

// ---------------------------------------------------------------- split view

function placeDivider() {
  const on = $("split").checked;
  $("img_b").hidden = !on;
  $("divider").hidden = !on;
  const pct = (view.split * 100).toFixed(1);
  $("divider").style.left = `${pct}%`;
  $("divider").setAttribute("aria-valuenow", Math.round(view.split * 100));
  $("img_b").style.clipPath = `inset(0 0 0 ${pct}%)`;
}

// ---------------------------------------------------------------- orbit, zoom, click

let drag = null;
let idle = null;

function changedView() {
  view.moved = true;
  refresh(true);
  clearTimeout(idle);
  idle = setTimeout(() => refresh(false), 250);
}

function setupView() {
  const v = $("view");
  v.addEventListener("pointerdown", (e) => {
    if (e.target === $("divider")) return;
    drag = { x: e.clientX, y: e.clientY, az: view.az, el: view.el, moved: false };
    v.setPointerCapture(e.pointerId);
  });
  v.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (!drag.moved && Math.hypot(dx, dy) < 4) return;
    drag.moved = true;
    view.az = drag.az - dx * 0.4;
    view.el = Math.max(-89, Math.min(89, drag.el + dy * 0.3));
    changedView();
  });
  v.addEventListener("pointerup", (e) => {
    const d = drag;
    drag = null;
    if (d && !d.moved) inspectAt(e.clientX, e.clientY);
  });
  v.addEventListener("wheel", (e) => {
    e.preventDefault();
    view.zoom = Math.max(0.05, Math.min(20, view.zoom * Math.exp(-e.deltaY * 0.001)));
    changedView();
  }, { passive: false });
  v.addEventListener("keydown", (e) => {
    const keys = { ArrowLeft: [5, 0], ArrowRight: [-5, 0], ArrowUp: [0, 5], ArrowDown: [0, -5] };
    if (keys[e.key]) {
      view.az += keys[e.key][0];
      view.el = Math.max(-89, Math.min(89, view.el + keys[e.key][1]));
    } else if (e.key === "+" || e.key === "=") view.zoom = Math.min(20, view.zoom * 1.1);
    else if (e.key === "-") view.zoom = Math.max(0.05, view.zoom / 1.1);
    else if (e.key === "Enter") {
      const r = $("img_a").getBoundingClientRect();
      inspectAt(r.left + r.width / 2, r.top + r.height / 2);
      return;
    } else return;
    e.preventDefault();
    changedView();
  });
  const div = $("divider");
  div.addEventListener("pointerdown", (e) => {
    e.stopPropagation();
    div.setPointerCapture(e.pointerId);
    const placeAt = (ev) => {
      const r = v.getBoundingClientRect();
      view.split = Math.max(0, Math.min(1, (ev.clientX - r.left) / r.width));
      placeDivider();
    };
    // Moves and the release are followed on the window, not the divider
    // alone: the pointer leaves the divider's 4 px at once, and pointer
    // capture is not kept by every input path. The release places it too;
    // a move with no button held means the release was missed.
    const move = (ev) => (ev.buttons === 0 ? up(ev) : placeAt(ev));
    const up = (ev) => {
      placeAt(ev);
      window.removeEventListener("pointermove", move);
      window.removeEventListener("pointerup", up);
    };
    window.addEventListener("pointermove", move);
    window.addEventListener("pointerup", up);
  });
  div.addEventListener("keydown", (e) => {
    const step = { ArrowLeft: -0.02, ArrowRight: 0.02 }[e.key];
    if (step === undefined) return;
    e.preventDefault();
    e.stopPropagation();
    view.split = Math.max(0, Math.min(1, view.split + step));
    placeDivider();
  });
}

// ---------------------------------------------------------------- inspector

async function inspectAt(cx, cy) {
  const r = $("img_a").getBoundingClientRect();
  const fx = (cx - r.left) / r.width, fy = (cy - r.top) / r.height;
  if (fx < 0 || fx >= 1 || fy < 0 || fy >= 1) return;
  const side = $("split").checked && fx >= view.split ? "b" : "a";
  const { w, h } = size();
  const q = query(side, false);
  q.delete("spp");
  q.set("x", Math.floor(fx * w));
  q.set("y", Math.floor(fy * h));
  const m = $("marker");
  m.hidden = false;
  m.style.left = `${fx * 100}%`;
  m.style.top = `${fy * 100}%`;
  try {
    const info = await getJSON(`/api/inspect?${q}`);
    showInspection(info);
  } catch (e) {
    setStatus(`inspect: ${e.message}`);
  }
}

const fmt = (x, d = 4) => (typeof x === "number" ? (Math.abs(x) >= 1e4 || (x !== 0 && Math.abs(x) < 1e-3) ? x.toExponential(2) : x.toFixed(d)) : String(x));

function showInspection(info) {
  const rows = [["pixel", `${info.x}, ${info.y}`]];
  if (!info.hit) rows.push(["hit", "background"]);
  else {
    rows.push(["object", `${info.object} (${info.material})`]);
    const tc = info.uv || info.mesh_uv;
    if (tc) {
      rows.push(["u, v", `${fmt(tc.u)}, ${fmt(tc.v)}`]);
      rows.push(["du/dx, dv/dx", `${fmt(tc.dudx)}, ${fmt(tc.dvdx)}`]);
      rows.push(["du/dy, dv/dy", `${fmt(tc.dudy)}, ${fmt(tc.dvdy)}`]);
    }
    if (info.layers) rows.push(["layers", info.layers.map((l, i) => `${i === info.layer ? "▶" : ""}${l.mode}: ${l.texture}`).join(", ") || "none"]);
    const t = info.trace;
    if (t) {
      rows.push(["texture", `${info.texture.name}, ${info.texture.levels.length} levels`]);
      rows.push(["filter", `${t.filter} (max aniso ${t.max_aniso}, LOD bias ${t.lod_bias})`]);
      rows.push(["footprint a, b", `(${fmt(t.a[0], 2)}, ${fmt(t.a[1], 2)}), (${fmt(t.b[0], 2)}, ${fmt(t.b[1], 2)}) texels`]);
      rows.push(["axes", `major ${fmt(Math.hypot(...t.major), 2)}, minor ${fmt(Math.hypot(...t.minor), 2)} texels`]);
      rows.push(["anisotropy", t.anisotropy == null ? "∞" : fmt(t.anisotropy, 2)]);
      rows.push(["level of detail", fmt(t.lod, 3)]);
      const lv = [...new Set(t.probes.map((p) => p.level))];
      rows.push(["levels read", lv.length ? lv.join(", ") : String(Math.round(t.lod))]);
      if (t.texels && t.probes.length > 1) {
        const wmax = Math.max(...t.probes.map((p) => p.weight));
        const what = t.filter === "ewa" ? `Gaussian over the ellipse (ratio ${fmt(t.filter_probes, 2)})` : `box over the parallelogram (${t.filter_probes} nodes)`;
        rows.push(["probes", `${t.probes.length} texels on level ${t.probes[0].level}, weights up to ${fmt(wmax, 3)}: ${what}`]);
      } else {
        rows.push(["probes", t.probes.map((p) => `L${p.level} ${fmt(p.weight, 3)}`).join(" ")]);
      }
    } else if (info.uv === null) rows.push(["texture", "the mesh has no texture coordinates"]);
    else rows.push(["texture", "no image texture on this material"]);
  }
  const tb = $("inspect_table").tBodies[0];
  tb.replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement("tr");
    const a = document.createElement("td"); a.textContent = k;
    const b = document.createElement("td"); b.textContent = v;
    tr.append(a, b);
    return tr;
  }));
  drawFootprint(info);
}

const levelImages = new Map(); // url -> Promise<HTMLImageElement>

function loadImage(url) {
  if (!levelImages.has(url)) {
    levelImages.set(url, new Promise((ok, fail) => {
      const im = new Image();
      im.onload = () => ok(im);
      im.onerror = () => fail(new Error(`cannot load ${url}`));
      im.src = url;
    }));
  }
  return levelImages.get(url);
}

/// The footprint, its ellipse and the probes over the mip level they read.
async function drawFootprint(info) {
  const c = $("footprint"), g = c.getContext("2d");
  g.setTransform(1, 0, 0, 1, 0, 0);
  g.clearRect(0, 0, c.width, c.height);
  c.dataset.drawn = "0";
  const t = info.trace;
  if (!t) return;
  const levels = info.texture.levels;
  const d = t.probes.length ? t.probes[0].level : Math.min(levels.length - 1, Math.max(0, Math.round(t.lod)));
  const [lw, lh] = levels[d];
  const k = lw / levels[0][0], kv = lh / levels[0][1];
  const tc = info.uv;
  const cx = tc.u * lw, cy = tc.v * lh;
  const ext = Math.max(Math.abs(t.a[0] * k) + Math.abs(t.b[0] * k), Math.abs(t.a[1] * kv) + Math.abs(t.b[1] * kv));
  const span = Math.max(6, Math.min(Math.max(lw, lh) * 3, ext * 1.6 + 3));
  const s = c.width / span;
  const url = `/api/texture?${new URLSearchParams({ scene: $("scene").value, name: info.texture.name, level: d })}`;
  let im;
  try { im = await loadImage(url); } catch (e) { setStatus(e.message); return; }
  // Texel (x, y) of level d at canvas ((x - cx) s + W/2, ...): the level tiled.
  g.imageSmoothingEnabled = false;
  g.setTransform(s, 0, 0, s, c.width / 2 - cx * s, c.height / 2 - cy * s);
  const pat = g.createPattern(im, "repeat");
  g.fillStyle = pat;
  g.fillRect(cx - span, cy - span, 2 * span, 2 * span);
  if (span < 40) { // the texel grid
    g.strokeStyle = "rgba(255,255,255,0.15)";
    g.lineWidth = 1 / s;
    g.beginPath();
    for (let x = Math.floor(cx - span); x <= cx + span; x++) { g.moveTo(x, cy - span); g.lineTo(x, cy + span); }
    for (let y = Math.floor(cy - span); y <= cy + span; y++) { g.moveTo(cx - span, y); g.lineTo(cx + span, y); }
    g.stroke();
  }
  // Texels (ewa, area): each texel filled, opacity by weight, under the outlines.
  if (t.texels && t.probes.length > 1) {
    const wmax = Math.max(...t.probes.map((p) => p.weight));
    for (const p of t.probes) {
      g.fillStyle = `rgba(255,40,80,${(0.85 * p.weight / wmax).toFixed(3)})`;
      g.fillRect(p.u * lw - 0.5, p.v * lh - 0.5, 1, 1);
    }
  }
  const ax = t.a[0] * k, ay = t.a[1] * kv, bx = t.b[0] * k, by = t.b[1] * kv;
  // The pixel's footprint: the parallelogram spanned by a and b.
  g.lineWidth = 2 / s;
  g.strokeStyle = "#ffd000";
  g.beginPath();
  g.moveTo(cx - (ax + bx) / 2, cy - (ay + by) / 2);
  g.lineTo(cx + (ax - bx) / 2, cy + (ay - by) / 2);
  g.lineTo(cx + (ax + bx) / 2, cy + (ay + by) / 2);
  g.lineTo(cx - (ax - bx) / 2, cy - (ay - by) / 2);
  g.closePath();
  g.stroke();
  // Its ellipse (the pixel's inscribed circle mapped by the Jacobian).
  const mx = t.major[0] * k / 2, my = t.major[1] * kv / 2, nx = t.minor[0] * k / 2, ny = t.minor[1] * kv / 2;
  g.strokeStyle = "#00e0ff";
  g.beginPath();
  for (let i = 0; i <= 64; i++) {
    const a = (i / 64) * 2 * Math.PI;
    const x = cx + mx * Math.cos(a) + nx * Math.sin(a), y = cy + my * Math.cos(a) + ny * Math.sin(a);
    if (i) g.lineTo(x, y); else g.moveTo(x, y);
  }
  g.stroke();
  // The probes: filled on this level, rings on the next; area by weight.
  if (!(t.texels && t.probes.length > 1)) for (const p of t.probes) {
    const r = Math.max(0.12, Math.sqrt(p.weight) * 0.9);
    const x = p.u * lw, y = p.v * lh;
    g.beginPath();
    g.arc(x, y, r, 0, 2 * Math.PI);
    if (p.level === d) { g.fillStyle = "rgba(255,40,80,0.85)"; g.fill(); }
    else { g.strokeStyle = "rgba(255,40,80,0.9)"; g.lineWidth = 1.5 / s; g.stroke(); }
  }
  g.setTransform(1, 0, 0, 1, 0, 0);
  g.fillStyle = "rgba(0,0,0,0.6)";
  g.fillRect(0, 0, c.width, 18);
  g.fillStyle = "#fff";
  g.font = "12px system-ui, sans-serif";
  g.fillText(`level ${d} (${lw}×${lh}), ${t.filter}, ${t.probes.length} ${t.texels ? "texel" : "probe"}(s)`, 4, 13);
  c.dataset.drawn = "1";
}

// ---------------------------------------------------------------- mip pyramid

function showPyramid() {
  const box = $("pyramid");
  box.replaceChildren();
  const name = $("texture").value;
  const tex = scene && scene.textures.find((t) => t.name === name);
  if (!tex || tex.kind !== "image") {
    box.textContent = scene && scene.textures.length ? "procedural texture: no mip levels" : "no textures";
    return;
  }
  tex.levels.forEach(([w, h], i) => {
    const f = document.createElement("figure");
    const im = document.createElement("img");
    im.src = `/api/texture?${new URLSearchParams({ scene: $("scene").value, name, level: i })}`;
    im.alt = `level ${i}`;
    const scale = Math.min(1, 128 / Math.max(w, h)) * Math.max(1, 16 / Math.max(w, h));
    im.width = Math.max(1, Math.round(w * scale));
    im.height = Math.max(1, Math.round(h * scale));
    const cap = document.createElement("figcaption");
    cap.textContent = `${i}: ${w}×${h}`;
    f.append(im, cap);
    box.append(f);
  });
}

// ---------------------------------------------------------------- scenes

async function loadScene() {
  setStatus("loading scene…");
  try {
    scene = await getJSON(`/api/scene?scene=${encodeURIComponent($("scene").value)}`);
  } catch (e) {
    scene = null;
    setStatus(`error: ${e.message}`);
    return;
  }
  resetView();
  const layers = $("layers");
  layers.replaceChildren(...scene.layer_modes.map((m) => {
    const l = document.createElement("label");
    const cb = document.createElement("input");
    cb.type = "checkbox"; cb.checked = true; cb.value = m;
    cb.addEventListener("change", () => refresh(false));
    l.append(cb, ` ${m}`);
    return l;
  }));
  if (!scene.layer_modes.length) layers.textContent = "none";
  const sel = $("texture");
  sel.replaceChildren(...scene.textures.map((t) => new Option(`${t.name}${t.kind === "image" ? "" : " (procedural)"}`, t.name)));
  const firstImage = scene.textures.find((t) => t.kind === "image");
  if (firstImage) sel.value = firstImage.name;
  showPyramid();
  $("marker").hidden = true;
  refresh(false);
}

function resetView() {
  view.az = scene ? scene.view[0] : 0;
  view.el = scene ? scene.view[1] : 0;
  view.zoom = 1;
  view.moved = false;
}

async function main() {
  const list = await getJSON("/api/scenes");
  const sel = $("scene");
  sel.replaceChildren(...list.map((s) => new Option(`${s.title}${s.kind === "model" ? " [model]" : ""}`, s.id)));
  const wanted = new URLSearchParams(location.search).get("scene") || "builtin:bench/plane_grazing";
  if (list.some((s) => s.id === wanted)) sel.value = wanted;
  sel.addEventListener("change", loadScene);
  for (const id of ["size", "spp", "shading", "debug", "filter", "max_aniso", "filter_b"]) {
    $(id).addEventListener("change", () => refresh(false));
  }
  $("lod_bias").addEventListener("input", () => { $("lod_bias_out").textContent = $("lod_bias").value; });
  $("lod_bias").addEventListener("change", () => refresh(false));
  $("split").addEventListener("change", () => { placeDivider(); refresh(false); });
  $("texture").addEventListener("change", showPyramid);
  $("reset").addEventListener("click", () => { resetView(); refresh(false); });
  setupView();
  placeDivider();
  await loadScene();
}

main().catch((e) => setStatus(`error: ${e.message}`));
