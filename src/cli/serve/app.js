// vkwave serve: draws the frames the server pushes (server-sent events),
// sends camera moves and settings. No build step, no dependencies.
"use strict";

const $ = (id) => document.getElementById(id);
const canvas = $("view");
const ctx = canvas.getContext("2d");
// Read by the browser test: frames drawn and the last one's stats.
window.vkwave = { frames: 0, last: null, errors: [] };

function showError(msg) {
  $("error").textContent = msg;
  window.vkwave.errors.push(msg);
}

async function post(path, body) {
  const r = await fetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: body === undefined ? "" : JSON.stringify(body),
  });
  let data = null;
  try { data = await r.json(); } catch (_) { /* 204 */ }
  if (!r.ok) {
    showError((data && data.error) || r.status + " " + r.statusText);
    return null;
  }
  $("error").textContent = "";
  return data;
}

// --- frames -------------------------------------------------------------
let pending = null;     // the newest frame not yet drawn (older ones dropped)
let drawing = false;
function drawNext() {
  if (drawing || !pending) return;
  const f = pending;
  pending = null;
  drawing = true;
  const img = new Image();
  img.onload = () => {
    if (canvas.width !== img.width || canvas.height !== img.height) {
      canvas.width = img.width;
      canvas.height = img.height;
    }
    ctx.drawImage(img, 0, 0);
    window.vkwave.frames += 1;
    window.vkwave.last = f;
    showStats(f);
    drawing = false;
    drawNext();
  };
  img.onerror = () => { drawing = false; drawNext(); };
  img.src = f.image;
}

function showStats(f) {
  const sweep = f.sweep_rows > 0 ? ` (+${Math.round(100 * f.sweep_rows / f.height)} %)` : "";
  const state = f.done ? ", done" : f.paused ? ", paused" : "";
  $("stats").textContent =
    `${f.spp} spp${sweep} · ${(f.samples_per_s / 1e6).toFixed(2)} Msamples/s · ` +
    `${f.mrays_per_s.toFixed(2)} Mrays/s · ${f.render_s.toFixed(1)} s rendering` +
    (f.denoised ? " · denoised" : "") + state;
}

function connect() {
  const es = new EventSource("/events");
  es.addEventListener("frame", (e) => {
    pending = JSON.parse(e.data);
    drawNext();
  });
  es.addEventListener("status", (e) => { $("status").textContent = e.data; });
  es.addEventListener("error", (e) => {
    if (e.data) { showError(e.data); refreshState(); }
  });
  es.onerror = () => { $("status").textContent = "connection lost; retrying..."; };
  es.onopen = () => { $("status").textContent = ""; };
}

// --- settings -----------------------------------------------------------
function fill(select, options) {
  select.innerHTML = "";
  for (const [value, label] of options) {
    const o = document.createElement("option");
    o.value = value;
    o.textContent = label;
    select.appendChild(o);
  }
}

async function refreshState() {
  const r = await fetch("/api/state");
  const s = await r.json();
  $("title").textContent = `${s.scene} on ${s.device}`;
  const k = s.settings;
  for (const key of ["integrator", "arch", "accel", "tonemap"]) $(key).value = k[key];
  $("max_depth").value = String(k.max_depth);
  $("denoise").value = k.denoise || "none";
  $("view_kind").value = k.view;
  $("exposure").value = k.exposure;
  $("exposure_value").textContent = k.exposure;
  if (s.choices.cameras.length > 0) {
    fill($("camera"), [["", "the file's default"], ...s.choices.cameras]);
    $("camera").value = k.camera || "";
    $("camera_row").hidden = false;
  }
  if (s.choices.variants.length > 0) {
    fill($("variant"), [["", "default materials"], ...s.choices.variants.map((v) => [v, v])]);
    $("variant").value = k.variant || "";
    $("variant_row").hidden = false;
  }
}

fill($("max_depth"), Array.from({ length: 16 }, (_, i) => [String(i + 1), String(i + 1)]));
for (const el of document.querySelectorAll("[data-setting]")) {
  el.addEventListener("change", async () => {
    const key = el.dataset.setting;
    const value = key === "max_depth" ? Number(el.value) : el.value;
    if ((await post("/api/settings", { [key]: value })) === null) refreshState();
  });
}
$("exposure").addEventListener("input", () => {
  $("exposure_value").textContent = $("exposure").value;
  post("/api/settings", { exposure: Number($("exposure").value) });
});
$("reset").addEventListener("click", () => post("/api/camera", "reset"));
$("save").addEventListener("click", async () => {
  const r = await post("/api/save");
  if (!r) return;
  $("saved").innerHTML = "";
  for (const f of r.files) {
    const a = document.createElement("a");
    a.href = f.url;
    a.textContent = f.name;
    a.download = f.name;
    $("saved").appendChild(a);
  }
});

// --- camera: one request in flight, later moves summed into the next ----
let inFlight = false;
let queued = null;     // {kind, d: [x, y]} or {kind: "zoom", f}
function move(kind, a, b) {
  if (queued && queued.kind === kind) {
    if (kind === "zoom") queued.f *= a; else { queued.d[0] += a; queued.d[1] += b; }
  } else {
    if (queued) flush();
    queued = kind === "zoom" ? { kind, f: a } : { kind, d: [a, b] };
  }
  flush();
}
async function flush() {
  if (inFlight || !queued) return;
  const q = queued;
  queued = null;
  inFlight = true;
  await post("/api/camera", q.kind === "zoom" ? { zoom: q.f } : { [q.kind]: q.d });
  inFlight = false;
  flush();
}

const pointers = new Map();
let pinch = null;
canvas.addEventListener("contextmenu", (e) => e.preventDefault());
canvas.addEventListener("pointerdown", (e) => {
  canvas.setPointerCapture(e.pointerId);
  pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey });
  if (pointers.size === 2) pinch = spread();
});
canvas.addEventListener("pointermove", (e) => {
  const p = pointers.get(e.pointerId);
  if (!p) return;
  const h = canvas.getBoundingClientRect().height || canvas.height;
  const dx = (e.clientX - p.x) / h, dy = (e.clientY - p.y) / h;
  p.x = e.clientX; p.y = e.clientY;
  if (pointers.size === 2) {
    const s = spread();
    if (pinch && s > 0) move("zoom", pinch / s);
    pinch = s;
  } else if (p.pan) {
    move("pan", -dx, dy);
  } else {
    move("orbit", dx * Math.PI, dy * Math.PI);
  }
});
const lift = (e) => { pointers.delete(e.pointerId); pinch = null; };
canvas.addEventListener("pointerup", lift);
canvas.addEventListener("pointercancel", lift);
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  move("zoom", Math.exp(e.deltaY * 0.001));
}, { passive: false });
function spread() {
  const [a, b] = [...pointers.values()];
  return Math.hypot(a.x - b.x, a.y - b.y);
}

refreshState();
connect();
