// The explorer's page: one current car and operating point, every view drawn from the JSON API
// (POST /api/...). Each view keeps its own request number and AbortController, so a slider move
// cancels the views' work in flight; the portrait asks for a coarse basin first, then a fine one
// under a cancel key the server honours.
"use strict";

const { Plot, fmt } = window.SkidPlot;

const SLIDERS = [
  // name, label, unit, min, max, step
  ["speed", "Speed V", "m/s", 5, 60, 0.5],
  ["mu", "Friction scale μ", "", 0.2, 1.5, 0.01],
  ["mass", "Mass m", "kg", 800, 3000, 10],
  ["yaw_inertia", "Yaw inertia J", "kg m²", 1000, 6000, 50],
  ["a_f", "CoG to front axle a_f (wheelbase kept)", "m", 0.5, 2.0, 0.01],
  ["tyre_peak", "Tyre peak-force scale", "", 0.5, 1.5, 0.01],
  ["tyre_stiffness", "Tyre cornering-stiffness scale", "", 0.5, 1.5, 0.01],
  ["delta", "Road-wheel angle δ (operating point)", "rad", -0.1, 0.1, 0.0005],
];
const MANOEUVRE = ["m-kind", "m-amp", "m-freq", "m-controller", "m-actuator", "m-maxangle", "m-maxrate", "m-tend"];
const CAR_FIELDS = ["speed", "mu", "mass", "yaw_inertia", "a_f", "tyre_peak", "tyre_stiffness"];

const S = {
  road: "lfr", upload: null, base: null,
  speed: 20, mu: 1, mass: 1500, yaw_inertia: 3000, a_f: 1.2, tyre_peak: 1, tyre_stiffness: 1,
  delta: 0.01,
};
const docs = {};           // the last document of each view (for downloads)
const seq = {};            // request numbers per view
const clientId = "tab-" + Math.random().toString(36).slice(2, 10);
window.explorer = { state: S, docs, latency: [], ready: {}, pending: {} };

const $ = (id) => document.getElementById(id);

// ---------- API ----------
function carInput(opts) {
  const c = {};
  if (S.upload && S.upload.name) c.name = S.upload.name;
  if (S.upload && S.upload.toml) c.toml = S.upload.toml; else c.road = S.upload && S.upload.road ? S.upload.road : S.road;
  if (S.upload && S.upload.tir) c.tir = S.upload.tir;
  for (const f of CAR_FIELDS) c[f] = S[f];
  if (opts && opts.noMu) delete c.mu;
  return c;
}

// A newer request of the same view makes the older one's answer stale (ignored when it comes).
// Requests are not aborted: closing a connection mid-request costs the browser a new one, and
// the one long request, the portrait, is stopped on the server by its cancel key instead.
async function api(view, route, body) {
  const n = (seq[view] = (seq[view] || 0) + 1);
  const pending = window.explorer.pending;
  pending[view] = route;
  let r, doc;
  try {
    r = await fetch(route, { method: "POST", body: JSON.stringify(body), headers: { "Content-Type": "application/json" } });
    doc = await r.json();
  } finally {
    if (n === seq[view]) delete pending[view];
  }
  if (n !== seq[view]) throw { superseded: true };
  if (!r.ok) throw { api: doc };
  return doc;
}

function showError(e, where) {
  if (e && (e.superseded || e.name === "AbortError")) return false;
  const msg = e && e.api ? e.api.error : String(e);
  $(where || "car-error").textContent = msg;
  return true;
}

// ---------- car panel ----------
function buildSliders() {
  const box = $("sliders");
  box.innerHTML = "";
  for (const [name, label, unit, lo, hi, step] of SLIDERS) {
    const d = document.createElement("div");
    d.className = "slider";
    d.innerHTML = `<div class="name"><span>${label}${unit ? " [" + unit + "]" : ""}</span><output id="v-${name}"></output></div>` +
      `<input type="range" id="s-${name}" min="${lo}" max="${hi}" step="${step}" aria-label="${label}">`;
    box.appendChild(d);
    const input = d.querySelector("input");
    input.value = S[name];
    input.addEventListener("input", () => {
      S[name] = Number(input.value);
      showValue(name);
      changed(name);
    });
    showValue(name);
  }
}

function showValue(name) {
  const v = S[name];
  $("v-" + name).textContent = name === "delta" ? `${v.toFixed(4)} (${(v * 180 / Math.PI).toFixed(2)}°)` : fmt(v, 4);
}

function setSlider(name, v) {
  const i = $("s-" + name);
  if (Number(i.max) < v) i.max = v;
  if (Number(i.min) > v) i.min = v;
  i.value = v;
  S[name] = v;
  showValue(name);
}

async function loadBase() {
  // The car's own values (before the sliders' changes) set the sliders' ranges and defaults.
  const base = { road: S.upload ? undefined : S.road, name: S.upload ? S.upload.name : undefined };
  if (S.upload && S.upload.toml) base.toml = S.upload.toml;
  if (S.upload && S.upload.tir) { base.tir = S.upload.tir; base.road = S.upload.road; }
  const doc = await api("base", "/api/car", { car: base });
  S.base = doc;
  const l = doc.wheelbase;
  $("s-a_f").min = (0.2 * l).toFixed(2);
  $("s-a_f").max = (0.8 * l).toFixed(2);
  return doc;
}

// A new car brings its own actuator limits into the manoeuvre panel.
function actuatorFrom(doc) {
  $("m-maxangle").value = (doc.actuator.max_angle * 180 / Math.PI).toFixed(2);
  $("m-maxrate").value = (doc.actuator.max_rate * 180 / Math.PI).toFixed(2);
}

function resetSlidersTo(doc) {
  setSlider("speed", doc.speed);
  setSlider("mu", 1);
  setSlider("mass", doc.mass);
  setSlider("yaw_inertia", doc.yaw_inertia);
  setSlider("a_f", doc.a_f);
  setSlider("tyre_peak", 1);
  setSlider("tyre_stiffness", 1);
}

async function refreshInfo() {
  try {
    const d = await api("car", "/api/car", { car: carInput() });
    $("car-error").textContent = "";
    $("car-info").textContent =
      `${d.name}: m = ${fmt(d.mass, 5)} kg, J = ${fmt(d.yaw_inertia, 5)} kg m², a_f = ${fmt(d.a_f, 4)} m, a_r = ${fmt(d.a_r, 4)} m\n` +
      `V = ${fmt(d.speed, 4)} m/s, μ = ${fmt(d.mu, 4)}, tyres: ${d.tyres.front}/${d.tyres.rear}\n` +
      `static axle loads ${fmt(d.axle_loads[0], 5)}, ${fmt(d.axle_loads[1], 5)} N (the paper's lumped axles do not depend on them; .tir axles do)\n` +
      `cornering stiffness at this μ: C_f = ${fmt(d.cornering_stiffness[0], 5)}, C_r = ${fmt(d.cornering_stiffness[1], 5)} N/rad\n` +
      `peak axle force at μ = 1: F_f = ${fmt(d.peak_forces[0], 5)}, F_r = ${fmt(d.peak_forces[1], 5)} N\n` +
      `actuator: ${d.actuator.model}, |δ_f| ≤ ${d.actuator.max_angle} rad, ${d.actuator.max_rate} rad/s, lag ${d.actuator.time_constant} s`;
    docs.car = d;
    return true;
  } catch (e) {
    showError(e);
    return false;
  }
}

// ---------- diagram ----------
const diagBeta = new Plot($("diagram-beta"), { xlabel: "δ [rad]", ylabel: "β [rad]", title: "sideslip β of the steady states" });
const diagR = new Plot($("diagram-r"), { xlabel: "δ [rad]", ylabel: "r [rad/s]", title: "yaw rate r of the steady states" });

function stabilitySegments(pts, key) {
  const segs = [];
  let cur = null;
  for (let i = 0; i < pts.length; i++) {
    const p = pts[i];
    if (!cur || cur.stable !== p.stable) {
      if (cur) { cur.xs.push(p.param); cur.ys.push(p.state[key]); }
      cur = { stable: p.stable, xs: [], ys: [] };
      segs.push(cur);
    }
    cur.xs.push(p.param);
    cur.ys.push(p.state[key]);
  }
  return segs;
}

function drawDiagram() {
  const doc = docs.diagram;
  if (!doc) return;
  for (const [plot, key, unit] of [[diagBeta, "beta", "rad"], [diagR, "r", "rad/s"]]) {
    plot.clear();
    let legendS = "stable", legendU = "unstable";
    for (const s of stabilitySegments(doc.points, key)) {
      plot.line(s.xs, s.ys, s.stable ? { color: "#1f5fa8", legend: legendS } : { color: "#c0392b", dash: "6 4", legend: legendU });
      if (s.stable) legendS = null; else legendU = null;
    }
    plot.vline(S.delta, { color: "#555", cls: "operating-point" });
    const sps = doc.special_points;
    plot.points(sps.map((p) => p.param), sps.map((p) => p.state[key]), { shape: "diamond", color: "#000", size: 5 });
    for (const p of sps) {
      // Beyond a fold lies no nearby steady state: the label goes on that side, off the data.
      const right = p.param > 0;
      plot.label(p.param, p.state[key], `${p.label} δ = ${fmt(p.param, 6)}`, {
        dx: right ? 10 : -10, dy: 4, anchor: right ? "start" : "end", cls: "sp-label",
        attrs: { "data-label": p.label, "data-param": String(p.param), "data-value": String(p.state[key]) },
      });
    }
    plot.draw();
  }
  const lps = doc.special_points.filter((p) => p.label === "LP");
  $("diagram-status").textContent = `the branch from straight-ahead driving: ${doc.points.length} points, ${lps.length} folds (LP), ${(doc.elapsed_s * 1e3).toFixed(2)} ms on the server; equilibria on other branches are in the portrait's table`;
}

async function refreshDiagram() {
  const doc = await api("diagram", "/api/diagram", { car: carInput(), window: [-0.1, 0.1] });
  docs.diagram = doc;
  drawDiagram();
}

// ---------- maps ----------
// δ shown over the slider's range (the curves are computed over ±0.3 rad).
const mapSpeed = new Plot($("map-speed"), { xlabel: "δ [rad]", ylabel: "V [m/s]", title: "fold curves in (δ, V) at the current μ", xlim: [-0.1, 0.1], ylim: [5, 60] });
const mapMu = new Plot($("map-mu"), { xlabel: "δ [rad]", ylabel: "μ (friction scale)", title: "fold curves in (δ, μ) at the current V", xlim: [-0.1, 0.1], ylim: [0.2, 1.5] });

function drawMap(plot, doc, second, yNow) {
  if (!doc) return;
  plot.clear();
  let legend = "fold curve (LP)";
  for (const c of doc.curves) {
    plot.line(c.points.map((p) => p.params.delta), c.points.map((p) => p.params[second]), { color: "#1f5fa8", legend });
    legend = null;
    for (const s of c.special_points) {
      plot.points([s.params.delta], [s.params[second]], { shape: "square", color: "#000", size: 4 });
      plot.label(s.params.delta, s.params[second], `${s.label}`, { dx: 7, dy: -7 });
    }
  }
  plot.points([S.delta], [yNow], { color: "#d35400", size: 6, legend: "operating point", cls: "operating-point", noExtent: true });
  plot.draw();
}

function drawMaps() {
  drawMap(mapSpeed, docs.mapSpeed, "speed", S.speed);
  drawMap(mapMu, docs.mapMu, "mu", S.mu);
  const t = (d) => (d ? (d.elapsed_s * 1e3).toFixed(1) + " ms" : "…");
  const none = (d, w) => (d && d.curves.length === 0 ? `; no fold with |δ| ≤ 0.3 rad over ${w}` : "");
  $("map-status").textContent = `server ${t(docs.mapSpeed)} (δ, V), ${t(docs.mapMu)} (δ, μ)` + none(docs.mapSpeed, "V = 5…60 m/s") + none(docs.mapMu, "μ = 0.2…1.5");
}

async function refreshMaps() {
  const dw = [-0.3, 0.3];
  const [a, b] = await Promise.all([
    api("mapSpeed", "/api/map", { car: carInput(), second: "speed", window: [5, 60], delta_window: dw }),
    api("mapMu", "/api/map", { car: carInput({ noMu: true }), second: "mu", window: [0.2, 1.5], delta_window: dw }),
  ]);
  docs.mapSpeed = a;
  docs.mapMu = b;
  drawMaps();
}

// A click is snapped to the sliders' steps.
const snap = (v, step) => Math.round(v / step) * step;
mapSpeed.onclick = (x, y) => { setSlider("delta", +snap(clamp(x, -0.1, 0.1), 0.0005).toFixed(4)); setSlider("speed", +snap(clamp(y, 5, 60), 0.5).toFixed(1)); changed("speed"); };
mapMu.onclick = (x, y) => { setSlider("delta", +snap(clamp(x, -0.1, 0.1), 0.0005).toFixed(4)); setSlider("mu", +snap(clamp(y, 0.2, 1.5), 0.01).toFixed(2)); changed("mu"); };
const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));

// ---------- portrait ----------
const portraitPlot = new Plot($("portrait"), { xlabel: "β [rad]", ylabel: "r [rad/s]", width: 460, height: 460, xlim: [-0.3, 0.3], ylim: [-0.6, 0.6] });
let trajectory = null;

function drawPortrait() {
  const doc = docs.portrait;
  if (!doc) return;
  const p = portraitPlot.clear();
  const [b0, b1] = doc.window.beta, [r0, r1] = doc.window.r;
  const n = doc.basin.grid, cells = doc.basin.cells;
  const rects = [];
  for (let j = 0; j < n; j++) {
    let start = -1;
    for (let i = 0; i <= n; i++) {
      const on = i < n && cells[j * n + i] === "1";
      if (on && start < 0) start = i;
      if (!on && start >= 0) {
        rects.push([b0 + start * (b1 - b0) / n, r0 + j * (r1 - r0) / n, b0 + i * (b1 - b0) / n, r0 + (j + 1) * (r1 - r0) / n]);
        start = -1;
      }
    }
  }
  p.rects(rects, { fill: "#cfe6cf", cls: "basin" });
  if (rects.length) p.points([NaN], [NaN], { fill: "#cfe6cf", color: "#8fbf8f", shape: "square", legend: "basin" });
  const m = Math.round(Math.sqrt(doc.field.length));
  const L = 0.38 / Math.max(1, m);
  p.arrows(doc.field.map(([x, y, fx, fy]) => {
    const ux = fx / (b1 - b0), uy = fy / (r1 - r0), nn = Math.hypot(ux, uy) || 1;
    return [x, y, L * ux / nn * (b1 - b0), L * uy / nn * (r1 - r0)];
  }), { color: "#aaa" });
  let ls = "stable manifold", lu = "unstable manifold";
  for (const s of doc.separatrices) {
    const st = s.manifold === "stable";
    p.line(s.beta, s.r, st ? { color: "#1f5fa8", width: 1.6, legend: ls } : { color: "#c0392b", width: 1.6, legend: lu });
    if (st) ls = null; else lu = null;
  }
  const eqs = (f) => doc.equilibria.filter(f);
  const st = eqs((e) => e.type.startsWith("stable")), sa = eqs((e) => e.type === "saddle"), other = eqs((e) => !e.type.startsWith("stable") && e.type !== "saddle");
  const at = (l) => [l.map((e) => e.state.beta), l.map((e) => e.state.r)];
  if (st.length) p.points(...at(st), { color: "#145a14", fill: "#2e8b2e", size: 5, legend: "stable" });
  if (sa.length) p.points(...at(sa), { color: "#000", fill: "#fff", shape: "square", size: 5, legend: "saddle" });
  if (other.length) p.points(...at(other), { color: "#000", fill: "#fff", size: 5, legend: "other" });
  p.draw();
  drawTrajectory();
  drawEquilibria();
}

function drawEquilibria() {
  const doc = docs.portrait;
  const rows = doc.equilibria.map((e) => {
    const ev = e.eigenvalues.map(([re, im]) => im ? `${fmt(re, 4)} ± ${fmt(Math.abs(im), 4)}i` : fmt(re, 4));
    const evs = e.eigenvalues[0][1] ? [ev[0]] : ev;
    return `<tr><td>${e.type.replace("_", " ")}</td><td>${fmt(e.state.beta, 6)}</td><td>${fmt(e.state.r, 6)}</td><td>${evs.join(", ")}</td></tr>`;
  });
  $("equilibria").innerHTML = `<table><thead><tr><th>type</th><th>β [rad]</th><th>r [rad/s]</th><th>eigenvalues [1/s]</th></tr></thead><tbody>${rows.join("")}</tbody></table>` +
    `<p>δ = ${fmt(S.delta, 6)} rad (${(S.delta * 180 / Math.PI).toFixed(2)}° road wheel, ${(S.delta * 180 / Math.PI * (docs.car ? docs.car.steering_ratio : 1)).toFixed(1)}° handwheel). ` +
    (doc.stable_index === null ? "No stable steady turn at this δ in the window: the car cannot hold this corner." : `The shaded basin, the states from which the car settles into the steady turn, covers ${(100 * doc.basin.fraction).toFixed(1)} % of the window (${doc.basin.grid}×${doc.basin.grid} cells).`) + "</p>";
}

function drawTrajectory(upto) {
  const svg = $("portrait");
  const old = svg.querySelector("#trajectory-layer");
  if (old) old.remove();
  if (!trajectory || trajectory.delta !== S.delta || !portraitPlot.map) return;
  const m = portraitPlot.map;
  const k = upto === undefined ? trajectory.t.length : upto;
  const g = window.SkidPlot.el("g", { id: "trajectory-layer", "clip-path": `url(#${portraitPlot.clipId})` }, svg);
  let d = "";
  for (let i = 0; i < k; i++) d += (i ? "L" : "M") + m.x(trajectory.beta[i]).toFixed(2) + " " + m.y(trajectory.r[i]).toFixed(2);
  window.SkidPlot.el("path", { id: "trajectory", d, fill: "none", stroke: "#6a1b9a", "stroke-width": 2.2, "data-points": k }, g);
  if (k > 0) window.SkidPlot.el("circle", { cx: m.x(trajectory.beta[k - 1]), cy: m.y(trajectory.r[k - 1]), r: 5, fill: "#6a1b9a" }, g);
}

let portraitSeq = 0;
// Stops the portrait in flight on the server (the next move's first act).
function cancelPortrait() {
  const n = ++portraitSeq;
  seq.portrait = (seq.portrait || 0) + 1;
  fetch("/api/cancel", { method: "POST", body: JSON.stringify({ key: clientId + "/portrait", seq: 2 * n }) }).catch(() => {});
}

async function refreshPortrait() {
  const n = ++portraitSeq;
  const base = { car: carInput(), delta: S.delta, beta: [-0.3, 0.3], r: [-0.6, 0.6], t_end: 20, arrows: 16 };
  const key = clientId + "/portrait";
  $("portrait-status").textContent = "coarse basin…";
  // Coarse at once, then refined; the next move cancels both (client abort and server key).
  const coarse = await api("portrait", "/api/portrait", Object.assign({ grid: 24, cancel: { key, seq: 2 * n } }, base));
  docs.portrait = coarse;
  drawPortrait();
  $("portrait-status").textContent = `coarse basin 24×24 (${(coarse.elapsed_s * 1e3).toFixed(0)} ms); refining…`;
  window.explorer.ready.portraitCoarse = n;
  window.explorer.portraitTimes = { coarse_server_ms: coarse.elapsed_s * 1e3 };
  const fine = await api("portrait", "/api/portrait", Object.assign({ grid: 96, cancel: { key, seq: 2 * n + 1 } }, base));
  docs.portrait = fine;
  drawPortrait();
  $("portrait-status").textContent = `basin 96×96 cells: ${(100 * fine.basin.fraction).toFixed(1)} % of the window (${(fine.elapsed_s * 1e3).toFixed(0)} ms)`;
  window.explorer.portraitTimes.fine_server_ms = fine.elapsed_s * 1e3;
  window.explorer.ready.portrait = n;
}

portraitPlot.onclick = async (beta, r) => {
  try {
    const doc = await api("trajectory", "/api/trajectory", { car: carInput(), delta: S.delta, state: [beta, r], t_end: 10 });
    trajectory = doc;
    docs.trajectory = doc;
    const what = doc.status === "spun" ? `spins (|β| = 90°) at t = ${doc.spin_time.toFixed(2)} s` :
      doc.status === "failed" ? `integration failed: ${doc.failure}` : `after ${doc.t[doc.t.length - 1]} s: β = ${fmt(doc.beta[doc.beta.length - 1], 4)} rad, r = ${fmt(doc.r[doc.r.length - 1], 4)} rad/s`;
    $("trajectory-status").textContent = `released at β = ${fmt(beta, 3)} rad, r = ${fmt(r, 3)} rad/s: ${what} (${doc.stats.rhs_evals} RHS evaluations)`;
    $("trajectory-status").dataset.status = doc.status;
    // Animate at 4× real time.
    const t0 = performance.now();
    const total = doc.t[doc.t.length - 1];
    const step = () => {
      if (trajectory !== doc) return;
      const tt = (performance.now() - t0) / 1000 * 4;
      let k = doc.t.findIndex((t) => t > tt);
      if (k < 0) k = doc.t.length;
      drawTrajectory(Math.max(1, k));
      if (tt < total) requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  } catch (e) {
    showError(e, "trajectory-status");
  }
};

// ---------- manoeuvre ----------
const mBeta = new Plot($("m-beta"), { xlabel: "t [s]", ylabel: "β [rad]", width: 330, height: 230 });
const mR = new Plot($("m-r"), { xlabel: "t [s]", ylabel: "r [rad/s]", width: 330, height: 230 });
const mDelta = new Plot($("m-delta"), { xlabel: "t [s]", ylabel: "δ [rad]", width: 330, height: 230 });
const mPath = new Plot($("m-path"), { xlabel: "X [m]", ylabel: "Y [m]", width: 1006, height: 340, equal: true, title: "path on the ground, car drawn to scale every 0.5 s" });

// The driver's program; a step at 0.5 s so that the plots show the car before it.
function steerSpec() {
  const kind = $("m-kind").value;
  const deg = $("m-amp").value.trim() === "" ? NaN : Number($("m-amp").value);
  if (!isFinite(deg) || deg === 0) throw { ui: `Amplitude "${$("m-amp").value}": expected a non-zero number of degrees of road-wheel angle` };
  if (kind === "dwell" && !(deg > 0 && deg <= 34.3)) throw { ui: `Amplitude ${deg}°: the sine with dwell takes (0, 34.3]° of road-wheel angle (0.6 rad)` };
  const a = deg * Math.PI / 180;
  const f = Number($("m-freq").value);
  if (kind === "sine" && !(f > 0 && f <= 50)) throw { ui: `Frequency "${$("m-freq").value}": expected a frequency in (0, 50] Hz` };
  if (kind === "step") return `step:${a}@0.5`;
  if (kind === "sine") return `sine:${a},${f}@0.5`;
  return `dwell:${a}`;
}
const freqFollows = () => { $("m-freq").disabled = $("m-kind").value !== "sine"; };
$("m-kind").addEventListener("change", freqFollows);

async function runManoeuvre() {
  $("m-status").textContent = "running…";
  $("m-status").className = "info";
  try {
    const doc = await api("manoeuvre", "/api/simulate", {
      car: carInput(), steer: steerSpec(), controller: $("m-controller").value,
      // The actuator is the controller's: open loop, the driver's angle reaches the wheels.
      actuator: $("m-controller").value === "none" ? undefined : $("m-actuator").value,
      max_steer: limited() ? Number($("m-maxangle").value) * Math.PI / 180 : undefined,
      max_steer_rate: limited() ? Number($("m-maxrate").value) * Math.PI / 180 : undefined,
      t_end: Number($("m-tend").value),
    });
    docs.manoeuvre = doc;
    drawManoeuvre();
  } catch (e) {
    if (e && e.superseded) return;
    // An error clears the old run's plots: nothing on the page belongs to another input.
    docs.manoeuvre = null;
    for (const p of [mBeta, mR, mDelta, mPath]) p.clear().draw();
    $("m-status").textContent = e && e.ui ? e.ui : e && e.api ? e.api.error : String(e);
    $("m-status").className = "info error";
    $("m-status").dataset.status = "error";
  }
}

function drawManoeuvre() {
  const doc = docs.manoeuvre;
  if (!doc) return;
  const s = doc.series;
  const marks = (p) => {
    if (doc.spin_time != null) { p.vline(doc.spin_time, { color: "#a40000", dash: "", width: 1.5 }); p.label(doc.spin_time, 0, "spin", { dx: 4, dy: -4, attrs: { fill: "#a40000" } }); }
    if (doc.lost_control_at != null) { p.vline(doc.lost_control_at, { color: "#d35400" }); p.label(doc.lost_control_at, 0, "|β| > limit", { dx: -4, dy: 14, anchor: "end", attrs: { fill: "#d35400" } }); }
  };
  mBeta.clear().line(s.t, s.beta, { color: "#1f5fa8", legend: "β" });
  if (s.beta_ref) mBeta.line(s.t, s.beta_ref, { color: "#888", dash: "5 3", legend: "reference" });
  marks(mBeta); mBeta.draw();
  mR.clear().line(s.t, s.r, { color: "#1f5fa8", legend: "r" });
  if (s.r_ref) mR.line(s.t, s.r_ref, { color: "#888", dash: "5 3", legend: "reference" });
  marks(mR); mR.draw();
  mDelta.clear().line(s.t, s.delta, { color: "#888", dash: "5 3", legend: "driver δ" }).line(s.t, s.delta_f, { color: "#c0392b", legend: "applied δ_f" });
  marks(mDelta); mDelta.draw();
  // The car to scale: body from a_f + 0.9 m ahead of the CoG to a_r + 0.9 m behind, 1.8 m wide;
  // heading ψ = course angle − β.
  mPath.clear().line(s.X, s.Y, { color: "#1f5fa8", legend: "CoG path" });
  const g = doc.car_geometry;
  const cars = [];
  let next = 0;
  for (let i = 1; i < s.t.length; i++) {
    if (s.t[i] < next) continue;
    next = s.t[i] + 0.5;
    const chi = Math.atan2(s.Y[i] - s.Y[i - 1], s.X[i] - s.X[i - 1]);
    const psi = chi - s.beta[i];
    const c = Math.cos(psi), sn = Math.sin(psi);
    const body = [[g.a_f + 0.9, 0.9], [g.a_f + 0.9, -0.9], [-(g.a_r + 0.9), -0.9], [-(g.a_r + 0.9), 0.9]];
    cars.push(body.map(([x, y]) => [s.X[i] + c * x - sn * y, s.Y[i] + sn * x + c * y]));
    // The front axle's line marks the nose.
    cars.push([[g.a_f, 0.9], [g.a_f, -0.9]].map(([x, y]) => [s.X[i] + c * x - sn * y, s.Y[i] + sn * x + c * y]));
  }
  mPath.polygons(cars, { color: "#333", width: 1 });
  if (doc.spin_time != null) {
    const k = s.t.findIndex((t) => t >= doc.spin_time);
    const i = k < 0 ? s.t.length - 1 : k;
    mPath.points([s.X[i]], [s.Y[i]], { color: "#a40000", size: 6, legend: "spin" });
  }
  mPath.draw();
  const st = $("m-status");
  const ctrl = $("m-controller").selectedOptions[0].textContent;
  let text;
  if (doc.status === "spun") {
    text = `${ctrl}: the car SPUN (|β| reached 90°) at t = ${doc.spin_time.toFixed(2)} s` + (doc.lost_control_at != null ? `, after losing control (|β| > ${fmt(doc.sideslip_limit * 180 / Math.PI, 3)}°) at t = ${doc.lost_control_at.toFixed(2)} s` : "");
    st.className = "info spun";
  }
  else if (doc.status === "failed") { text = `${ctrl}: integration failed: ${doc.failure}`; st.className = "info spun"; }
  else {
    text = `${ctrl}: completed ${doc.t_final} s without spinning` + (doc.lost_control_at != null ? `, but lost control (|β| > ${fmt(doc.sideslip_limit * 180 / Math.PI, 3)}°) at t = ${doc.lost_control_at.toFixed(2)} s` : ", control kept");
    st.className = doc.lost_control_at != null ? "info spun" : "info held";
  }
  // Open loop the driver's program reaches the wheels as given (no actuator): no rate to state.
  text += ($("m-controller").value === "none" ? `; peak |δ| = ${fmt(doc.peak_delta_f, 3)} rad (the driver's, no actuator in the loop)` :
    `; actuator peak |δ_f| = ${fmt(doc.peak_delta_f, 3)} rad, peak rate ${fmt(doc.peak_delta_f_rate, 3)} rad/s`) + (doc.warnings.length ? "\n" + doc.warnings.join("\n") : "");
  st.textContent = text;
  st.dataset.status = doc.status;
}

$("m-run").addEventListener("click", () => { saveHash(); runManoeuvre(); });
const limited = () => $("m-controller").value !== "none" && $("m-actuator").value === "limited";
const actuatorFollows = () => {
  $("m-actuator").disabled = $("m-controller").value === "none";
  $("m-maxangle").disabled = $("m-maxrate").disabled = !limited();
};
$("m-actuator").addEventListener("change", actuatorFollows);
$("m-controller").addEventListener("change", () => { actuatorFollows(); saveHash(); });
for (const id of MANOEUVRE) $(id).addEventListener("change", saveHash);

// ---------- downloads ----------
function download(name, text, type) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

function csv(cols) {
  const names = Object.keys(cols);
  const n = Math.max(...names.map((k) => cols[k].length));
  const rows = [names.join(",")];
  for (let i = 0; i < n; i++) rows.push(names.map((k) => (cols[k][i] === undefined ? "" : cols[k][i])).join(","));
  return rows.join("\n") + "\n";
}

const VIEWS = {
  diagram: { svgs: ["diagram-beta", "diagram-r"], json: () => docs.diagram, csv: () => csv({ delta: docs.diagram.points.map((p) => p.param), beta: docs.diagram.points.map((p) => p.state.beta), r: docs.diagram.points.map((p) => p.state.r), stable: docs.diagram.points.map((p) => p.stable) }) },
  map: { svgs: ["map-speed", "map-mu"], json: () => ({ speed: docs.mapSpeed, mu: docs.mapMu }), csv: () => {
    const rows = ["map,curve,delta,value"];
    for (const [name, d, k] of [["speed", docs.mapSpeed, "speed"], ["mu", docs.mapMu, "mu"]]) d.curves.forEach((c, j) => c.points.forEach((p) => rows.push(`${name},${j},${p.params.delta},${p.params[k]}`)));
    return rows.join("\n") + "\n";
  } },
  portrait: { svgs: ["portrait"], json: () => ({ portrait: docs.portrait, trajectory: docs.trajectory || null }), csv: () => {
    const rows = ["kind,index,beta,r"];
    docs.portrait.separatrices.forEach((s, j) => s.beta.forEach((b, i) => rows.push(`${s.manifold},${j},${b},${s.r[i]}`)));
    if (docs.trajectory) docs.trajectory.beta.forEach((b, i) => rows.push(`trajectory,0,${b},${docs.trajectory.r[i]}`));
    return rows.join("\n") + "\n";
  } },
  manoeuvre: { svgs: ["m-beta", "m-r", "m-delta", "m-path"], json: () => docs.manoeuvre, csv: () => { const s = docs.manoeuvre.series; return csv({ t: s.t, delta: s.delta, delta_f: s.delta_f, beta: s.beta, r: s.r, X: s.X, Y: s.Y }); } },
};

for (const box of document.querySelectorAll(".downloads")) {
  const v = VIEWS[box.dataset.view];
  const add = (label, fn) => { const b = document.createElement("button"); b.textContent = label; b.addEventListener("click", fn); box.appendChild(b); };
  box.appendChild(document.createTextNode("download: "));
  add("JSON", () => v.json() && download(`${box.dataset.view}.json`, JSON.stringify(v.json(), null, 1), "application/json"));
  add("CSV", () => { try { download(`${box.dataset.view}.csv`, v.csv(), "text/csv"); } catch (e) { /* nothing drawn yet */ } });
  for (const id of v.svgs) add(`SVG ${id}`, () => download(`${id}.svg`, new XMLSerializer().serializeToString($(id)), "image/svg+xml"));
}

// ---------- state in the URL ----------
function saveHash() {
  const q = new URLSearchParams();
  if (!S.upload) q.set("road", S.road); else q.set("uploaded", "1");
  if (docs.manoeuvre) q.set("run", "1");
  for (const f of CAR_FIELDS.concat(["delta"])) q.set(f, S[f]);
  for (const id of MANOEUVRE) q.set(id, $(id).value);
  history.replaceState(null, "", "#" + q.toString());
  $("share").href = location.href;
}

function loadHash() {
  const q = new URLSearchParams(location.hash.slice(1));
  if (q.get("road") === "hfr" || q.get("road") === "lfr") S.road = q.get("road");
  const over = {}, bad = [];
  for (const f of CAR_FIELDS.concat(["delta"])) {
    if (!q.has(f)) continue;
    const v = Number(q.get(f)), i = $("s-" + f);
    // Outside a slider's range the value is not taken (the link was edited or is from elsewhere).
    if (isFinite(v) && v >= Number(i.min) && v <= Number(i.max)) over[f] = v; else bad.push(`${f}=${q.get(f)}`);
  }
  if (q.get("uploaded")) bad.unshift("the link was made with an uploaded car file, which links do not carry: this is the LFR paper car with the link's values");
  if (bad.length) window.explorer.hashNote = "link: " + bad.join("; ") + (bad.length > 1 || !q.get("uploaded") ? " (values outside the sliders' ranges are not taken)" : "");
  if (q.get("run")) window.explorer.rerun = true;
  for (const id of MANOEUVRE) {
    if (!q.has(id)) continue;
    const e = $(id);
    if (e.tagName === "SELECT" && ![...e.options].some((o) => o.value === q.get(id))) continue;
    e.value = q.get(id);
  }
  actuatorFollows();
  freqFollows();
  return over;
}

// ---------- wiring ----------
let moveSeq = 0;
async function changed(name) {
  const t0 = performance.now();
  cancelPortrait();
  saveHash();
  const n = ++moveSeq;
  if (name === "delta") {
    drawDiagram();
    drawMaps();
    clearTrajectory();
    refreshPortrait().catch((e) => showError(e, "portrait-status"));
    return;
  }
  // Results of the old car are not left standing: the released trajectory goes, the
  // manoeuvre is run again after the views.
  clearTrajectory();
  // The car's check, the diagram and the maps at once; the portrait (the heavy view, coarse
  // then fine) after them, so it does not compete with the views the slider must move.
  const info = refreshInfo();
  try {
    await Promise.all([refreshDiagram(), refreshMaps()]);
    if (n === moveSeq) {
      const ms = performance.now() - t0;
      window.explorer.latency.push({ slider: name, ms });
      window.explorer.ready.views = n;
    }
  } catch (e) {
    showError(e);
  }
  if ((await info) && n === moveSeq) {
    if (docs.manoeuvre || window.explorer.rerun) { window.explorer.rerun = false; runManoeuvre(); }
    refreshPortrait().catch((e) => showError(e, "portrait-status"));
  }
}

function clearTrajectory() {
  trajectory = null;
  docs.trajectory = null;
  $("trajectory-status").textContent = "";
  delete $("trajectory-status").dataset.status;
  drawTrajectory();
}

$("road").addEventListener("change", async () => {
  S.road = $("road").value;
  if (S.road === "upload") return;
  S.upload = null;
  $("road").querySelector("[value=upload]").disabled = true;
  const base = await loadBase();
  resetSlidersTo(base);
  actuatorFrom(base);
  changed("road");
});

$("upload").addEventListener("change", async () => {
  const f = $("upload").files[0];
  if (!f) return;
  const text = await f.text();
  // A .tir goes on both axles of the current car (an uploaded car file keeps its body).
  const prevToml = S.upload && S.upload.toml;
  const up = f.name.toLowerCase().endsWith(".tir")
    ? (prevToml ? { toml: prevToml, tir: text, name: `${S.upload.name} on ${f.name}` } : { tir: text, road: S.upload && S.upload.road ? S.upload.road : S.road === "upload" ? "lfr" : S.road, name: `${S.road === "upload" ? "lfr" : S.road} paper car on ${f.name}` })
    : { toml: text, name: f.name };
  const prev = S.upload;
  S.upload = up;
  try {
    const base = await loadBase();
    $("car-error").textContent = "";
    $("road").querySelector("[value=upload]").disabled = false;
    $("road").value = "upload";
    resetSlidersTo(base);
    actuatorFrom(base);
    changed("upload");
  } catch (e) {
    S.upload = prev;
    const msg = e && e.api ? e.api.error : String(e);
    $("car-error").textContent = `${f.name}: ${msg}\n(the car before it is still the one shown)`;
    $("upload").value = "";
  }
});

(async function init() {
  buildSliders();
  const over = loadHash();
  $("road").value = S.road;
  try {
    resetSlidersTo(await loadBase());
  } catch (e) {
    showError(e);
  }
  for (const [k, v] of Object.entries(over)) setSlider(k, v);
  await changed("init");
  if (window.explorer.hashNote) $("car-error").textContent = window.explorer.hashNote;
  window.explorer.ready.init = true;
})();
