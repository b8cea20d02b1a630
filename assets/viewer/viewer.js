// gaitplan viewer: a form for every request field, the three calls, and
// drawings of the answer (stick figure, ZMP and margin plots, margin map,
// optimiser iterations; in 3-D a top view and the frontal plane). Plain DOM and canvas, no dependencies; the page is
// served by the planner itself, so every call is same-origin.
"use strict";

// ---- the request's fields (docs/api.md "Inputs", "plan", "optimise", "Terrain",
// "The lateral plane")

const PI = Math.PI;
const link = (name, length, mass, inertia) => [
  [`robot.${name}.length`, "length", "m", length],
  [`robot.${name}.mass`, "mass", "kg", mass],
  [`robot.${name}.inertia`, "inertia", "kg·m²", inertia],
  [`robot.${name}.com_ratio`, "centre of mass ratio (from the proximal joint)", "", 0.5],
];

// [path, label, unit, default (number or text shown), options]
const GROUPS = [
  { title: "Call", open: true, fields: [
    ["preset", "preset", "", "none", { choices: ["", "paper-fig7", "paper-fig8"] }],
    ["steps", "steps of a whole walk, from rest to rest", "", "none (one steady period)", { int: true }],
    ["token", "bearer token (only when the server has auth on)", "", "none", { secret: true }],
  ]},
  { title: "Gait", open: true, fields: [
    ["gait.step_length", "step length D_s", "m", 0.5],
    ["gait.step_period", "step period T_c", "s", 0.9],
    ["gait.double_support", "double support T_d", "s", 0.18],
    ["gait.apex_time", "apex time T_o", "s", "(T_c + T_d)/2"],
    ["gait.apex_x", "apex x L_ao", "m", 0.25],
    ["gait.apex_lift", "apex lift H_ao", "m", 0.16],
    ["gait.toe_off_angle", "toe-off angle q_b", "rad", -0.4],
    ["gait.heel_strike_angle", "heel-strike angle q_f", "rad", 0.2],
    ["gait.hip_height", "hip height z_h", "m", 0.75],
    ["gait.trunk_angle", "trunk angle θ_h", "rad", PI / 2],
    ["gait.heel_off_delay", "heel-off delay T_h", "s", 0],
    ["gait.foot_model", "foot model", "", "spline", { choices: ["", "spline", "rolling"] }],
    ["gait.stride_ends", "stride ends", "", "clamped", { choices: ["", "clamped", "rest"] }],
  ]},
  { title: "Terrain", fields: [
    ["terrain.kind", "kind", "", "level", { choices: ["level", "slope", "stairs"], noEmpty: true }],
    ["terrain.angle", "slope angle α (+ uphill, |α| ≤ 0.35)", "rad", "required", { kind: "slope" }],
    ["terrain.rise", "rise per step H (+ up, |H| ≤ 0.3)", "m", "required", { kind: "stairs" }],
    ["terrain.riser_offset", "riser offset d_r", "m", "(l_af + D_s − l_ab)/2", { kind: "stairs" }],
  ]},
  { title: "Lateral plane (3-D)", fields: [
    ["lateral", "plan in 3-D: sway, support polygon, lateral ZMP", "", "off", { bool: true, toggle: true }],
    ["lateral.hip_width", "hip width (between the hip joints)", "m", 0.2, { lateral: true }],
    ["lateral.foot_width", "foot width (the sole's)", "m", 0.1, { lateral: true }],
    ["lateral.step_width", "step width W (between the ankles, ≥ foot width)", "m", "the hip width", { lateral: true }],
    ["footsteps", "footsteps instead of steps: a JSON list of {side, x, y, yaw, gait}", "", "none", { lateral: true, json: true }],
  ]},
  { title: "Robot: trunk", fields: link("trunk", 0.6, 36, 0.69) },
  { title: "Robot: thigh", fields: link("thigh", 0.4, 7.0, 0.16) },
  { title: "Robot: shin", fields: link("shin", 0.4, 3.7, 0.08) },
  { title: "Robot: foot and gravity", fields: [
    ["robot.foot.mass", "mass", "kg", 1.3],
    ["robot.foot.inertia", "inertia", "kg·m²", 0.01],
    ["robot.foot.ankle_height", "ankle height l_an", "m", 0.1],
    ["robot.foot.heel_length", "ankle to heel l_ab", "m", 0.1],
    ["robot.foot.toe_length", "ankle to toe l_af", "m", 0.13],
    ["robot.foot.com_along", "centre of mass along the sole c_fu", "", 0.5],
    ["robot.foot.com_below", "centre of mass below the ankle c_fn", "", 0.5],
    ["robot.gravity", "gravity g", "m/s²", 9.81],
  ]},
  { title: "Sampling", fields: [
    ["sampling.dt", "time step dt (divides T_c)", "s", 0.005],
    ["sampling.contact_tolerance", "contact tolerance ε", "m", 0.001],
  ]},
  { title: "Evaluate: hip knots", op: "evaluate", fields: [
    ["hip.x_sd", "hip x at the step start x_sd", "m", "required"],
    ["hip.x_ed", "hip x at the end of double support x_ed", "m", "required"],
    ["hip.y_s", "hip y at the step start y_s (3-D)", "m", "−W/8", { lateral: true }],
    ["hip.y_e", "hip y at the end of double support y_e (3-D)", "m", "W/8", { lateral: true }],
  ]},
  { title: "Plan: grid search", op: "plan", fields: [
    ["search.resolution", "resolution", "m", 0.005],
    ["search.x_sd.0", "x_sd from", "m", "0"],
    ["search.x_sd.1", "x_sd to", "m", "D_s/2"],
    ["search.x_ed.0", "x_ed from", "m", "D_s/2"],
    ["search.x_ed.1", "x_ed to", "m", "D_s"],
    ["search.map", "return the margin map (the API's default is off)", "", "on here", { bool: true, checked: true }],
    ["search.heel_off_delay.0", "heel-off delay T_h from", "s", "not searched"],
    ["search.heel_off_delay.1", "heel-off delay T_h to", "s", "not searched"],
    ["search.heel_off_delay.2", "heel-off delay T_h step", "s", "not searched"],
  ]},
  { title: "Optimise", op: "optimise", fields: [
    ["start.x_sd", "start x_sd", "m", "the 10 mm grid's best"],
    ["start.x_ed", "start x_ed", "m", "the 10 mm grid's best"],
    ["knots_per_phase", "knots per phase (0: the paper's two-knot hip)", "", 0, { int: true }],
    ["smoothness_weight", "smoothness weight", "", 1e-4],
    ["max_iterations", "max iterations", "", 50, { int: true }],
    ["tolerance", "tolerance", "m", 1e-7],
  ]},
];

// What a preset changes (docs/api.md: paper-fig7 is the defaults).
const PRESETS = {
  "paper-fig8": { "gait.toe_off_angle": 0, "gait.heel_strike_angle": 0, "gait.apex_lift": 0.02 },
};

const FIELDS = [];
GROUPS.forEach((g) => g.fields.forEach(([path, label, unit, def, opt = {}]) =>
  FIELDS.push({ path, label, unit, def, opt, op: g.op, group: g })));
const byPath = Object.fromEntries(FIELDS.map((f) => [f.path, f]));
const $ = (id) => document.getElementById(id);
const idOf = (path) => "f-" + path.replace(/\./g, "-");
const input = (path) => $(idOf(path));

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === false || v == null) continue;
    e.setAttribute(k, v === true ? "" : v);
  }
  children.forEach((c) => e.append(c));
  return e;
}

function showDefault(f) {
  const preset = PRESETS[input("preset").value] || {};
  const v = f.path in preset ? preset[f.path] : f.def;
  return typeof v === "number" ? String(v) : v;
}

function buildForm() {
  const root = $("fields");
  for (const g of GROUPS) {
    const d = el("details", { open: g.open || false });
    d.append(el("summary", {}, g.title));
    for (const [path] of g.fields) {
      const f = byPath[path];
      const id = idOf(path);
      const unit = f.unit ? ` [${f.unit}]` : "";
      const row = el("div", { class: "field", "data-path": path });
      const errId = "err-" + id;
      const label = el("label", { for: id }, f.label + unit);
      let control;
      if (f.opt.choices) {
        control = el("select", { id, name: path, "aria-describedby": `meta-${id} ${errId}` });
        for (const c of f.opt.choices) {
          control.append(el("option", { value: c }, c === "" ? `default (${f.def})` : c));
        }
      } else if (f.opt.json) {
        control = el("textarea", { id, name: path, rows: 4, spellcheck: "false", "aria-describedby": `meta-${id} ${errId}` });
      } else if (f.opt.bool) {
        control = el("input", { id, name: path, type: "checkbox", checked: f.opt.checked, "aria-describedby": `meta-${id} ${errId}` });
      } else {
        control = el("input", {
          id, name: path, type: f.opt.secret ? "password" : "text",
          inputmode: f.opt.secret ? null : "decimal", autocomplete: "off", spellcheck: "false",
          "aria-describedby": `meta-${id} ${errId}`,
        });
      }
      const meta = el("span", { class: "meta", id: `meta-${id}` }, `${path} · default ${f.def}${unit}`);
      row.append(label, control, meta, el("span", { class: "field-error", id: errId, "aria-live": "polite" }));
      d.append(row);
    }
    root.append(d);
  }
  input("token").value = sessionStorage.getItem("gaitplan-token") || "";
  input("token").closest(".field").querySelector(".meta").textContent =
    "Authorization: Bearer …; kept for this tab only, never put in the page's address";
}

function refreshForm() {
  const kind = input("terrain.kind").value;
  const lateral = input("lateral").checked;
  for (const f of FIELDS) {
    const i = input(f.path);
    if (f.opt.kind) i.closest(".field").hidden = f.opt.kind !== kind;
    if (f.opt.lateral) i.closest(".field").hidden = !lateral;
    if (!f.opt.choices && !f.opt.bool) i.placeholder = showDefault(f);
  }
}

// ---- the request

function setPath(obj, path, value) {
  const keys = path.split(".");
  let o = obj;
  keys.slice(0, -1).forEach((k, n) => {
    if (o[k] === undefined) o[k] = /^\d+$/.test(keys[n + 1]) ? [] : {};
    o = o[k];
  });
  o[keys[keys.length - 1]] = value;
}

function parse(f, raw) {
  const v = Number(raw);
  if (raw === "" || !Number.isFinite(v)) return { error: "not a number" };
  if (f.opt.int && !Number.isInteger(v)) return { error: "must be a whole number" };
  return { value: v };
}

/// The request of `op` from the form, or the fields' errors.
function build(op) {
  const req = {};
  const errors = {};
  const kind = input("terrain.kind").value;
  const lateral = input("lateral").checked;
  for (const f of FIELDS) {
    if (f.path === "token" || (f.op && f.op !== op)) continue;
    // The toggle is no request field: it switches `lateral` (an object) on.
    if (f.opt.toggle) { if (lateral) req.lateral = {}; continue; }
    if (f.opt.lateral && !lateral) continue;
    if (f.path.startsWith("terrain.") && (kind === "level" || (f.opt.kind && f.opt.kind !== kind))) continue;
    const i = input(f.path);
    if (f.opt.bool) { setPath(req, f.path, i.checked); continue; }
    const raw = i.value.trim();
    if (raw === "") continue;
    if (f.opt.choices) { setPath(req, f.path, raw); continue; }
    if (f.opt.json) {
      try { setPath(req, f.path, JSON.parse(raw)); } catch (e) { errors[f.path] = `not JSON: ${e.message}`; }
      continue;
    }
    const p = parse(f, raw);
    if (p.error) errors[f.path] = p.error; else setPath(req, f.path, p.value);
  }
  // A range is a pair (a triple for heel_off_delay): all given or none.
  for (const [name, n] of [["search.x_sd", 2], ["search.x_ed", 2], ["search.heel_off_delay", 3]]) {
    const given = [...Array(n).keys()].filter((k) => input(`${name}.${k}`).value.trim() !== "");
    if (op === "plan" && given.length > 0 && given.length < n) {
      [...Array(n).keys()].filter((k) => !given.includes(k))
        .forEach((k) => { errors[`${name}.${k}`] = `give every value of ${name} or none`; });
    }
  }
  if (op === "evaluate") {
    for (const k of ["hip.x_sd", "hip.x_ed"]) {
      if (input(k).value.trim() === "" && !errors[k]) errors[k] = "required for evaluate (a plan's best point fills it)";
    }
  }
  req.output = { series: true };
  return { req, errors };
}

// ---- the page's address: every field set, the call and the view

function saveState() {
  const p = new URLSearchParams();
  for (const f of FIELDS) {
    if (f.path === "token") continue;
    const i = input(f.path);
    if (f.opt.bool) { if (i.checked !== !!f.opt.checked) p.set(f.path, i.checked ? "1" : "0"); continue; }
    const v = i.value.trim();
    if (v !== "" && !(f.opt.noEmpty && v === f.def)) p.set(f.path, v);
  }
  if (state.op) p.set("op", state.op);
  if ($("view").value !== "period") p.set("view", $("view").value);
  history.replaceState(null, "", "#" + p.toString());
}

function loadState() {
  const p = new URLSearchParams(location.hash.slice(1));
  for (const [k, v] of p) {
    const f = byPath[k];
    if (!f || k === "token") continue;
    if (f.opt.bool) input(k).checked = v === "1"; else input(k).value = v;
  }
  if (p.get("view") === "walk") $("view").value = "walk";
  return p.get("op");
}

// ---- calls

const state = { op: null, response: null, time: 0, playing: false, last: null };

function clearErrors() {
  document.querySelectorAll(".field-error").forEach((e) => { e.textContent = ""; });
  document.querySelectorAll("[aria-invalid]").forEach((e) => e.removeAttribute("aria-invalid"));
  $("error").hidden = true;
}

/// The input an error's `field` names: itself, its first part, or its nearest parent.
function fieldFor(name) {
  if (!name) return null;
  // `footsteps[3].side` is the footsteps field's.
  name = name.replace(/\[\d+\]/g, "");
  for (let p = name; p; p = p.includes(".") ? p.slice(0, p.lastIndexOf(".")) : "") {
    if (byPath[p]) return byPath[p];
    const child = FIELDS.find((f) => f.path.startsWith(p + ".") && !input(f.path).closest(".field").hidden);
    if (child) return child;
  }
  return null;
}

function showFieldError(name, message, focus) {
  const f = fieldFor(name);
  if (!f) return false;
  const i = input(f.path);
  i.setAttribute("aria-invalid", "true");
  $("err-" + idOf(f.path)).textContent = message;
  i.closest("details").open = true;
  if (focus) { i.focus(); i.scrollIntoView({ block: "center" }); }
  return true;
}

function showError(text) {
  $("error").textContent = text;
  $("error").hidden = false;
}

function busy(on, text) {
  document.querySelectorAll(".actions button").forEach((b) => { b.disabled = on; });
  $("status").textContent = text;
}

async function run(op) {
  clearErrors();
  const { req, errors } = build(op);
  const names = Object.keys(errors);
  if (names.length) {
    names.forEach((n, k) => showFieldError(n, errors[n], k === 0));
    showError(`${names.length} field${names.length > 1 ? "s" : ""} to fix before calling ${op}`);
    return;
  }
  const token = input("token").value.trim();
  sessionStorage.setItem("gaitplan-token", token);
  const headers = { "Content-Type": "application/json", Accept: "application/json" };
  if (token) headers.Authorization = "Bearer " + token;
  busy(true, `${op}…`);
  const started = performance.now();
  let response, body;
  try {
    response = await fetch("v1/" + op, { method: "POST", headers, body: JSON.stringify(req) });
    const text = await response.text();
    try { body = JSON.parse(text); } catch (_) { body = { error: { code: "http_" + response.status, message: text.slice(0, 300), field: null } }; }
  } catch (e) {
    busy(false, "");
    showError(`${op}: the server did not answer (${e.message})`);
    return;
  }
  const ms = (performance.now() - started).toFixed(0);
  busy(false, "");
  if (!response.ok) {
    const e = body.error || { code: "http_" + response.status, message: JSON.stringify(body), field: null };
    const where = e.code === "unauthorized" ? "token" : e.field;
    showFieldError(where, e.message, true);
    showError(`${op}: HTTP ${response.status} ${e.code}${e.field ? " (" + e.field + ")" : ""}: ${e.message}`);
    $("status").textContent = `${op} failed after ${ms} ms`;
    return;
  }
  state.op = op;
  state.response = body;
  state.request = req;
  $("run-export").disabled = false;
  $("status").textContent = `${op} answered in ${ms} ms`;
  const blob = new Blob([JSON.stringify(body, null, 2)], { type: "application/json" });
  const a = $("download");
  if (a.href) URL.revokeObjectURL(a.href);
  a.href = URL.createObjectURL(blob);
  a.download = `gaitplan-${op}.json`;
  a.classList.remove("disabled");
  a.removeAttribute("aria-disabled");
  if (body.hip && op !== "evaluate") {
    input("hip.x_sd").value = body.hip.x_sd;
    input("hip.x_ed").value = body.hip.x_ed;
    if (body.hip.y_s != null) {
      input("hip.y_s").value = body.hip.y_s;
      input("hip.y_e").value = body.hip.y_e;
    }
  }
  saveState();
  render();
  if (window.innerWidth <= 800) $("results").scrollIntoView({ block: "start" });
}

// ---- exports (docs/simulation.md): the last answered call's request, planned
// again by the server as that call and written in the chosen format

async function exportFiles() {
  if (!state.request) return;
  const format = $("export-format").value;
  const headers = { "Content-Type": "application/json", Accept: "application/json" };
  const token = input("token").value.trim();
  if (token) headers.Authorization = "Bearer " + token;
  const list = $("export-files");
  list.textContent = "";
  busy(true, `export ${format}…`);
  let response, body;
  try {
    response = await fetch(`v1/export?format=${encodeURIComponent(format)}&op=${encodeURIComponent(state.op)}`,
      { method: "POST", headers, body: JSON.stringify(state.request) });
    body = await response.json();
  } catch (e) {
    busy(false, "");
    showError(`export: the server did not answer (${e.message})`);
    return;
  }
  busy(false, "");
  $("run-export").disabled = false;
  if (!response.ok) {
    const e = body.error || {};
    showError(`export: HTTP ${response.status} ${e.code}: ${e.message}`);
    return;
  }
  for (const f of body.files) {
    const a = document.createElement("a");
    // A binary file (the MCAP recording) comes as base64 (docs/api.md).
    const data = f.encoding === "base64"
      ? Uint8Array.from(atob(f.content), (c) => c.charCodeAt(0))
      : f.content;
    a.href = URL.createObjectURL(new Blob([data], { type: f.media_type }));
    a.download = f.name;
    a.textContent = f.name;
    a.className = "export-file";
    list.append(a, " ");
  }
  $("status").textContent = `exported ${body.files.length} file${body.files.length > 1 ? "s" : ""} as ${format}`;
}

// ---- the answer

const mm = (v) => (v == null ? "–" : (v * 1000).toFixed(3));

function render() {
  const r = state.response;
  const m = r.margin;
  const items = [["call", state.op, "call"], [spatial() ? "3-D margin [mm]" : "margin [mm]", mm(m.min), "margin-min"],
    ["binding at t [s]", m.min_time.toFixed(4), "min-time"], ["kind", m.min_kind],
    ["mean margin [mm]", mm(m.mean)], ["swing clearance [mm]", mm(m.swing_clearance)]];
  if (m.sagittal_min != null) items.push(["sagittal min [mm]", mm(m.sagittal_min), "sagittal-min"], ["lateral min [mm]", mm(m.lateral_min), "lateral-min"]);
  if (r.hip) items.push(["hip x_sd, x_ed [m]", `${r.hip.x_sd.toFixed(4)}, ${r.hip.x_ed.toFixed(4)}`, "best"]);
  if (r.hip && r.hip.y_s != null) items.push(["hip y_s, y_e [m]", `${r.hip.y_s.toFixed(4)}, ${r.hip.y_e.toFixed(4)}`, "best-y"]);
  if (r.search) items.push(["grid points", `${r.search.evaluated} (${r.search.infeasible} infeasible)`]);
  if (r.status) items.push(["status", r.status], ["start margin [mm]", mm(r.start_margin)]);
  if (r.walk) items.push(["whole walk margin [mm]", mm(r.walk.margin.whole.min), "walk-min"]);
  if (m.warnings && m.warnings.length) items.push(["warnings", m.warnings.map((w) => `${w.code} at ${w.time}`).join("; ")]);
  $("summary").replaceChildren(...items.map(([k, v, id]) => el("div", {}, el("dt", {}, k), el("dd", { id }, String(v)))));
  $("view-choice").hidden = !r.walk;
  if (!r.walk) $("view").value = "period";
  const s = series();
  const scrub = $("scrub");
  scrub.max = s.t.length - 1;
  scrub.disabled = false;
  $("play").disabled = false;
  setTime(s.t[0]);
  $("map-panel").hidden = !(r.search && r.search.map);
  $("lateral-views").hidden = !spatial();
  $("iter-panel").hidden = !r.iterations;
  drawAll();
}

const series = () => ($("view").value === "walk" && state.response.walk ? state.response.walk.series : state.response.series);

/// Whether the answer is 3-D: its series carry the lateral ZMP and polygons.
const spatial = () => { const s = series(); return !!(s.zmp_y && s.zmp_y.length === s.t.length && s.region); };

/// The support polygon's y extent at sample i.
function polygonY(s, i) {
  const ys = s.region[i].map((v) => v[1]);
  return [Math.min(...ys), Math.max(...ys)];
}

function nearest(t, x) {
  let lo = 0, hi = t.length - 1;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (t[mid] <= x) lo = mid; else hi = mid; }
  return x - t[lo] <= t[hi] - x ? lo : hi;
}

function setTime(t) {
  const s = series();
  state.time = t;
  const i = nearest(s.t, t);
  $("scrub").value = i;
  $("scrub").setAttribute("aria-valuetext", `t = ${s.t[i].toFixed(3)} s`);
  $("time").textContent = s.t[i].toFixed(3);
  $("zmp").textContent = s.zmp_x[i].toFixed(4);
  $("region").textContent = `${s.region_min[i].toFixed(3)}, ${s.region_max[i].toFixed(3)}`;
  $("margin-now").textContent = (s.margin[i] * 1000).toFixed(2);
  if (spatial()) {
    const [lo, hi] = polygonY(s, i);
    $("zmp-y").textContent = s.zmp_y[i].toFixed(4);
    $("polygon-y").textContent = `${lo.toFixed(3)}, ${hi.toFixed(3)}`;
    $("hip-y").textContent = s.hip_y[i].toFixed(4);
  }
  return i;
}

// ---- drawing

function canvas(id) {
  const c = $(id);
  if (!c.dataset.h) c.dataset.h = c.getAttribute("height");
  const h = Number(c.dataset.h);
  const w = c.clientWidth || 600;
  const dpr = window.devicePixelRatio || 1;
  c.style.height = h + "px";
  c.width = Math.round(w * dpr);
  c.height = Math.round(h * dpr);
  const ctx = c.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.font = "12px system-ui, sans-serif";
  return { ctx, w, h };
}

const css = (name) => getComputedStyle(document.documentElement).getPropertyValue(name).trim();

// The resolved number of a field: the form's, the preset's, or the default.
function value(path) {
  const raw = input(path).value.trim();
  if (raw !== "" && Number.isFinite(Number(raw))) return Number(raw);
  const preset = PRESETS[input("preset").value] || {};
  return path in preset ? preset[path] : byPath[path].def;
}

function terrain() {
  const kind = input("terrain.kind").value;
  const D = value("gait.step_length");
  if (kind === "slope") {
    const a = Number(input("terrain.angle").value) || 0;
    return { ground: (x) => x * Math.tan(a), zmpPoint: (s) => [s * Math.cos(a), s * Math.sin(a)], rise: D * Math.tan(a),
      along: (x, z) => x * Math.cos(a) + z * Math.sin(a) };
  }
  if (kind === "stairs") {
    const H = Number(input("terrain.rise").value) || 0;
    const laf = value("robot.foot.toe_length"), lab = value("robot.foot.heel_length");
    const r = input("terrain.riser_offset").value.trim();
    const dr = r !== "" && Number.isFinite(Number(r)) ? Number(r) : (laf + D - lab) / 2;
    const ground = (x) => Math.ceil((x - dr) / D) * H; // tread j: x in [x_r(j-1), x_r(j)), x_r(j) = jD + d_r
    return { ground, zmpPoint: (s) => [s, ground(s)], rise: H, stairs: { D, dr, H }, along: (x) => x };
  }
  return { ground: () => 0, zmpPoint: (s) => [s, 0], rise: 0, along: (x) => x };
}

/// Every point of the figure at sample i: the knees from the hip angles
/// (docs/model.md §6: hip = φ_th − θ_h + π), the shins to the ankles, the
/// soles from the ankles and foot angles (§2).
function pose(s, i) {
  const th = value("gait.trunk_angle");
  const lth = value("robot.thigh.length"), ltr = value("robot.trunk.length");
  const lan = value("robot.foot.ankle_height"), lab = value("robot.foot.heel_length"), laf = value("robot.foot.toe_length");
  const hip = [s.hip_x[i], s.hip_z ? s.hip_z[i] : value("gait.hip_height")];
  const legs = ["left", "right"].map((side) => {
    const phi = s.joints[side + "_hip"][i] + th - PI;
    const knee = [hip[0] + lth * Math.cos(phi), hip[1] + lth * Math.sin(phi)];
    const ankle = [s[side].x[i], s[side].z[i]];
    const a = s[side].angle[i];
    const u = [Math.cos(a), Math.sin(a)], n = [-Math.sin(a), Math.cos(a)];
    const sole = (along) => [ankle[0] - lan * n[0] + along * u[0], ankle[1] - lan * n[1] + along * u[1]];
    return { side, knee, ankle, heel: sole(-lab), toe: sole(laf) };
  });
  return { hip, head: [hip[0] + ltr * Math.cos(th), hip[1] + ltr * Math.sin(th)], legs };
}

function drawStick() {
  const { ctx, w, h } = canvas("stick");
  ctx.clearRect(0, 0, w, h);
  if (!state.response) return;
  const s = series();
  const ter = terrain();
  const poses = s.t.map((_, i) => pose(s, i));
  let x0 = Infinity, x1 = -Infinity, z0 = 0, z1 = -Infinity;
  for (const p of poses) {
    for (const q of [p.hip, p.head, ...p.legs.flatMap((l) => [l.knee, l.heel, l.toe])]) {
      x0 = Math.min(x0, q[0]); x1 = Math.max(x1, q[0]); z0 = Math.min(z0, q[1]); z1 = Math.max(z1, q[1]);
    }
  }
  x0 -= 0.1; x1 += 0.1;
  z0 = Math.min(z0, ter.ground(x0), ter.ground(x1)) - 0.05; z1 += 0.05;
  const i = Number($("scrub").value);
  const p = poses[i];
  // A period fits the canvas; a whole walk is followed at the same scale.
  const follow = $("view").value === "walk";
  const k = follow ? (h - 20) / (z1 - z0) : Math.min((w - 20) / (x1 - x0), (h - 20) / (z1 - z0));
  if (follow) x0 = p.hip[0] - w / 2 / k;
  const ox = follow ? 0 : (w - k * (x1 - x0)) / 2, oz = h - (h - k * (z1 - z0)) / 2;
  const P = (q) => [ox + (q[0] - x0) * k, oz - (q[1] - z0) * k];
  const line = (pts, color, width, dash = []) => {
    ctx.beginPath(); ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash);
    pts.forEach((q, n) => { const [a, b] = P(q); if (n) ctx.lineTo(a, b); else ctx.moveTo(a, b); });
    ctx.stroke(); ctx.setLineDash([]);
  };
  // ground (stairs: treads and risers)
  const g = [];
  const gx0 = x0 - ox / k, gx1 = x0 + (w - ox) / k; // the canvas's edges
  for (let n = 0; n <= 400; n++) {
    const x = gx0 + ((gx1 - gx0) * n) / 400;
    if (g.length && ter.ground(x) !== g[g.length - 1][1]) g.push([x, g[g.length - 1][1]]);
    g.push([x, ter.ground(x)]);
  }
  ctx.fillStyle = "#e7e2d8";
  ctx.beginPath();
  g.forEach((q, n) => { const [a, b] = P(q); if (n) ctx.lineTo(a, b); else ctx.moveTo(a, b); });
  ctx.lineTo(w, h); ctx.lineTo(0, h); ctx.closePath(); ctx.fill();
  line(g, "#8a7f6a", 1.5);
  // paths of the hip and the ankles, faint
  line(poses.map((p) => p.hip), "#999", 1, [3, 3]);
  for (const n of [0, 1]) line(poses.map((p) => p.legs[n].ankle), n ? "#e8a27c" : "#86aee8", 1, [3, 3]);
  // support region and ZMP
  line([ter.zmpPoint(s.region_min[i]), ter.zmpPoint(s.region_max[i])].map((q) => [q[0], q[1] + 0.006]), css("--region"), 5);
  for (const l of p.legs) {
    const color = css(l.side === "left" ? "--left" : "--right");
    line([p.hip, l.knee, l.ankle], color, 4);
    ctx.fillStyle = color;
    ctx.beginPath();
    [l.ankle, l.heel, l.toe].forEach((q, n) => { const [a, b] = P(q); if (n) ctx.lineTo(a, b); else ctx.moveTo(a, b); });
    ctx.closePath(); ctx.globalAlpha = 0.35; ctx.fill(); ctx.globalAlpha = 1;
    line([l.ankle, l.heel, l.toe, l.ankle], color, 2);
    for (const q of [l.knee, l.ankle]) { const [a, b] = P(q); ctx.beginPath(); ctx.arc(a, b, 3.5, 0, 2 * PI); ctx.fill(); }
  }
  line([p.hip, p.head], "#444", 6);
  const [hx, hz] = P(p.hip);
  ctx.fillStyle = "#444"; ctx.beginPath(); ctx.arc(hx, hz, 5, 0, 2 * PI); ctx.fill();
  const [zx, zz] = P(ter.zmpPoint(s.zmp_x[i]));
  ctx.fillStyle = css("--zmp"); ctx.beginPath(); ctx.arc(zx, zz - 6, 6, 0, 2 * PI); ctx.fill();
  ctx.fillStyle = "#333";
  ctx.fillText(`t = ${s.t[i].toFixed(3)} s`, 8, 16);
  // a 10 cm scale bar
  const [sa, sb] = P([x0 + 0.05, z1 - 0.04]);
  ctx.fillRect(w - 20 - 0.1 * k, sb, 0.1 * k, 3); ctx.fillText("10 cm", w - 20 - 0.1 * k, sb - 4);
  void sa;
}

/// The lateral plane's widths of the answered request (docs/api.md "The
/// lateral plane": the step width defaults to the hip width).
function widths() {
  const l = (state.request && state.request.lateral) || {};
  const hip = l.hip_width != null ? l.hip_width : 0.2;
  return { foot: l.foot_width != null ? l.foot_width : 0.1, step: l.step_width != null ? l.step_width : hip };
}

/// The top view (x forward, y to the left, one scale): the footprints (each
/// place a sole lies flat), the feet at the scrubbed sample (dashed when off
/// the ground), its support polygon, the ZMP's and the hip's paths with
/// their points now. On a slope its x is the distance along the slope, as
/// the ZMP's and the polygon's are (docs/api.md "The lateral plane").
function drawTop() {
  const { ctx, w, h } = canvas("top");
  ctx.clearRect(0, 0, w, h);
  if (!state.response || !spatial()) return;
  const ter = terrain();
  const raw = series();
  if (raw.left.yaw && raw.left.yaw.length === raw.t.length) { drawFootsteps(ctx, w, h, raw); return; }
  const s = { ...raw, hip_x: raw.hip_x.map((x, n) => ter.along(x, raw.hip_z ? raw.hip_z[n] : 0)) };
  const i = Number($("scrub").value);
  const lan = value("robot.foot.ankle_height"), lab = value("robot.foot.heel_length"), laf = value("robot.foot.toe_length");
  const { foot, step } = widths();
  // A sole point's distance along the ground and its height above the
  // ground under it, at `along` from the ankle (model.md §2, §10).
  const sole = (side, n, along) => {
    const a = s[side].angle[n];
    const x = s[side].x[n] + lan * Math.sin(a) + along * Math.cos(a), z = s[side].z[n] - lan * Math.cos(a) + along * Math.sin(a);
    return [ter.along(x, z), z - ter.ground(x)];
  };
  let x0 = Infinity, x1 = -Infinity;
  for (const side of ["left", "right"]) {
    s.t.forEach((_, n) => { x0 = Math.min(x0, sole(side, n, -lab)[0]); x1 = Math.max(x1, sole(side, n, laf)[0]); });
  }
  const ys = [...s.zmp_y, ...s.hip_y, step / 2 + foot / 2, -step / 2 - foot / 2];
  let y0 = Math.min(...ys) - 0.03, y1 = Math.max(...ys) + 0.03;
  x0 -= 0.05; x1 += 0.05;
  // A period fits the canvas; a whole walk is followed, 1.5 m in view.
  const follow = $("view").value === "walk" && x1 - x0 > 1.5;
  const k = Math.min((w - 20) / (follow ? 1.5 : x1 - x0), (h - 30) / (y1 - y0));
  if (follow) x0 = s.hip_x[i] - w / 2 / k;
  const ox = follow ? 0 : (w - k * (x1 - x0)) / 2, oy = (h - k * (y1 - y0)) / 2;
  const P = ([x, y]) => [ox + (x - x0) * k, oy + (y1 - y) * k];
  const path = (pts, close) => {
    ctx.beginPath();
    pts.forEach((q, n) => { const [a, b] = P(q); if (n) ctx.lineTo(a, b); else ctx.moveTo(a, b); });
    if (close) ctx.closePath();
  };
  // the feet: left at y = +W/2, right at −W/2
  const eps = value("sampling.contact_tolerance");
  // One footprint per stance: consecutive ones of a foot lie two steps apart.
  const apart = value("gait.step_length") / 2;
  const rect = (heel, toe, y) => path([[heel, y - foot / 2], [toe, y - foot / 2], [toe, y + foot / 2], [heel, y + foot / 2]], true);
  for (const [side, y] of [["left", step / 2], ["right", -step / 2]]) {
    const color = css(side === "left" ? "--left" : "--right");
    let last = -Infinity;
    s.t.forEach((_, n) => {
      const heel = sole(side, n, -lab), toe = sole(side, n, laf);
      if (Math.max(Math.abs(heel[1]), Math.abs(toe[1])) > eps || Math.abs(heel[0] - last) < apart) return;
      last = heel[0];
      rect(heel[0], toe[0], y);
      ctx.fillStyle = color; ctx.globalAlpha = 0.12; ctx.fill(); ctx.globalAlpha = 1;
    });
    const heel = sole(side, i, -lab), toe = sole(side, i, laf);
    const down = Math.min(heel[1], toe[1]) <= eps;
    rect(heel[0], toe[0], y);
    ctx.strokeStyle = color; ctx.lineWidth = 2;
    ctx.setLineDash(down ? [] : [4, 3]); ctx.stroke(); ctx.setLineDash([]);
  }
  topOverlay(ctx, P, path, s, i, k, w, h, "y to the left");
}

/// What both top views draw over the feet: the support polygon at sample
/// `i`, the hip's and the ZMP's paths with their points now, the time and
/// a 10 cm scale (`P` maps (x, y) to the `w` × `h` canvas at `k` px/m).
function topOverlay(ctx, P, path, s, i, k, w, h, label) {
  path(s.region[i], true);
  ctx.fillStyle = "rgba(26,127,55,0.22)"; ctx.fill();
  ctx.strokeStyle = css("--region"); ctx.lineWidth = 2; ctx.stroke();
  const line = (xs, yv, color, width, dash = []) => {
    path(xs.map((x, n) => [x, yv[n]]), false);
    ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash); ctx.stroke(); ctx.setLineDash([]);
  };
  line(s.hip_x, s.hip_y, "#666", 1.5, [4, 3]);
  line(s.zmp_x, s.zmp_y, css("--zmp"), 1.5);
  const dot = (q, color, r) => { const [a, b] = P(q); ctx.fillStyle = color; ctx.beginPath(); ctx.arc(a, b, r, 0, 2 * PI); ctx.fill(); };
  dot([s.hip_x[i], s.hip_y[i]], "#444", 5);
  dot([s.zmp_x[i], s.zmp_y[i]], css("--zmp"), 5);
  ctx.fillStyle = "#333"; ctx.textAlign = "left"; ctx.textBaseline = "alphabetic";
  ctx.fillText(`t = ${s.t[i].toFixed(3)} s · ${label}`, 8, 16);
  ctx.fillRect(w - 20 - 0.1 * k, h - 12, 0.1 * k, 3); ctx.fillText("10 cm", w - 20 - 0.1 * k, h - 16);
}

/// The top view of a footstep walk (docs/api.md "Footstep walks"): each
/// foot's series carries its ankle's y and heading, so the soles are drawn
/// turned, where they stood flat and where they are at the scrubbed sample,
/// with the support polygon, the ZMP's and the hip's paths; the whole walk
/// fits the canvas.
function drawFootsteps(ctx, w, h, s) {
  const i = Number($("scrub").value);
  const lan = value("robot.foot.ankle_height"), lab = value("robot.foot.heel_length"), laf = value("robot.foot.toe_length");
  const { foot } = widths();
  const eps = value("sampling.contact_tolerance");
  // The sole's outline at sample n, and whether it lies on the ground.
  const sole = (side, n) => {
    const f = s[side], a = f.angle[n], c = Math.cos(f.yaw[n]), sn = Math.sin(f.yaw[n]);
    const at = (along, across) => {
      const u = lan * Math.sin(a) + along * Math.cos(a);
      return [f.x[n] + u * c - across * sn, f.y[n] + u * sn + across * c];
    };
    const heights = [-lab, laf].map((along) => f.z[n] - lan * Math.cos(a) + along * Math.sin(a));
    return { pts: [at(-lab, -foot / 2), at(laf, -foot / 2), at(laf, foot / 2), at(-lab, foot / 2)], down: Math.max(...heights) <= eps };
  };
  const all = [];
  for (const side of ["left", "right"]) s.t.forEach((_, n) => all.push(...sole(side, n).pts));
  all.push(...s.hip_x.map((x, n) => [x, s.hip_y[n]]), ...s.zmp_x.map((x, n) => [x, s.zmp_y[n]]));
  const x0 = Math.min(...all.map((q) => q[0])) - 0.05, x1 = Math.max(...all.map((q) => q[0])) + 0.05;
  const y0 = Math.min(...all.map((q) => q[1])) - 0.05, y1 = Math.max(...all.map((q) => q[1])) + 0.05;
  const k = Math.min((w - 20) / (x1 - x0), (h - 30) / (y1 - y0));
  const ox = (w - k * (x1 - x0)) / 2, oy = (h - k * (y1 - y0)) / 2;
  const P = ([x, y]) => [ox + (x - x0) * k, oy + (y1 - y) * k];
  const path = (pts, close) => {
    ctx.beginPath();
    pts.forEach((q, n) => { const [a, b] = P(q); if (n) ctx.lineTo(a, b); else ctx.moveTo(a, b); });
    if (close) ctx.closePath();
  };
  for (const side of ["left", "right"]) {
    const color = css(side === "left" ? "--left" : "--right");
    let last = null;
    s.t.forEach((_, n) => {
      const f = s[side], q = sole(side, n);
      if (!q.down || (last && Math.hypot(f.x[n] - last[0], f.y[n] - last[1]) < 0.01)) return;
      last = [f.x[n], f.y[n]];
      path(q.pts, true);
      ctx.fillStyle = color; ctx.globalAlpha = 0.12; ctx.fill(); ctx.globalAlpha = 1;
    });
    const q = sole(side, i);
    path(q.pts, true);
    ctx.strokeStyle = color; ctx.lineWidth = 2;
    ctx.setLineDash(q.down ? [] : [4, 3]); ctx.stroke(); ctx.setLineDash([]);
  }
  topOverlay(ctx, P, path, s, i, k, w, h, "footsteps from above");
}

/// The frontal plane against time: the sway y_h and the ZMP's y inside the
/// support polygon's y extent.
function drawFrontal() {
  if (!state.response || !spatial()) return;
  const s = series();
  const i = Number($("scrub").value);
  const walk = $("view").value === "walk";
  const m = walk ? state.response.walk.margin.whole : state.response.margin;
  const extent = s.t.map((_, n) => polygonY(s, n));
  const lo = extent.map((e) => e[0]), hi = extent.map((e) => e[1]);
  plot("frontal-plot", {
    x: s.t, xlabel: walk ? "time t [s]" : "time from the step start t [s]", ylabel: "y [m] (to the left)", cursor: s.t[i],
    marks: [{ x: m.min_time, color: css("--zmp"), dash: [5, 4], label: `binding: ${m.min_kind} at ${m.min_time.toFixed(3)} s` }],
    band: { lo, hi },
    lines: [
      { y: lo, color: css("--region"), label: "polygon y min" },
      { y: hi, color: "#5b8f29", dash: [4, 3], label: "polygon y max" },
      { y: s.zmp_y, color: css("--zmp"), width: 2, label: "ZMP y" },
      { y: s.hip_y, color: "#444", width: 1.5, dash: [2, 3], label: "sway y_h" },
    ],
  });
}

function ticks(lo, hi, n) {
  const span = hi - lo || 1;
  const step0 = span / n, mag = Math.pow(10, Math.floor(Math.log10(step0)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= step0);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

function fmt(v) { return Math.abs(v) >= 100 || v === 0 ? String(Number(v.toPrecision(6))) : String(Number(v.toPrecision(3))); }

/// A time plot: lines over a shared x, a shaded band, marked instants.
function plot(id, { x, lines, band, marks = [], cursor, ylabel, xlabel }) {
  const { ctx, w, h } = canvas(id);
  ctx.clearRect(0, 0, w, h);
  const L = 58, R = 10, T = lines.some((l) => l.label) ? 26 : 10, B = 34;
  const ys = lines.flatMap((l) => l.y).concat(band ? [...band.lo, ...band.hi] : []).filter((v) => v != null && Number.isFinite(v));
  let y0 = Math.min(...ys), y1 = Math.max(...ys);
  const pad = (y1 - y0) * 0.06 || 1e-3; y0 -= pad; y1 += pad;
  const xa = x[0], xb = x[x.length - 1];
  const X = (v) => L + ((v - xa) / (xb - xa || 1)) * (w - L - R);
  const Y = (v) => T + (1 - (v - y0) / (y1 - y0)) * (h - T - B);
  ctx.strokeStyle = "#ddd"; ctx.fillStyle = "#555"; ctx.lineWidth = 1;
  ctx.textAlign = "right"; ctx.textBaseline = "middle";
  for (const v of ticks(y0, y1, 5)) { ctx.beginPath(); ctx.moveTo(L, Y(v)); ctx.lineTo(w - R, Y(v)); ctx.stroke(); ctx.fillText(fmt(v), L - 4, Y(v)); }
  ctx.textAlign = "center"; ctx.textBaseline = "top";
  for (const v of ticks(xa, xb, 8)) { ctx.beginPath(); ctx.moveTo(X(v), T); ctx.lineTo(X(v), h - B); ctx.stroke(); ctx.fillText(fmt(v), X(v), h - B + 3); }
  ctx.fillText(xlabel, (L + w - R) / 2, h - 15);
  ctx.save(); ctx.translate(12, (T + h - B) / 2); ctx.rotate(-PI / 2); ctx.textBaseline = "middle"; ctx.fillText(ylabel, 0, 0); ctx.restore();
  if (band) {
    ctx.fillStyle = "rgba(26,127,55,0.14)";
    ctx.beginPath();
    x.forEach((v, n) => (n ? ctx.lineTo(X(v), Y(band.hi[n])) : ctx.moveTo(X(v), Y(band.hi[n]))));
    for (let n = x.length - 1; n >= 0; n--) ctx.lineTo(X(x[n]), Y(band.lo[n]));
    ctx.closePath(); ctx.fill();
  }
  for (const l of lines) {
    ctx.beginPath(); ctx.strokeStyle = l.color; ctx.lineWidth = l.width || 1.5; ctx.setLineDash(l.dash || []);
    x.forEach((v, n) => (n ? ctx.lineTo(X(v), Y(l.y[n])) : ctx.moveTo(X(v), Y(l.y[n]))));
    ctx.stroke(); ctx.setLineDash([]);
  }
  for (const m of marks) {
    ctx.strokeStyle = m.color; ctx.lineWidth = 1.5; ctx.setLineDash(m.dash || []);
    ctx.beginPath(); ctx.moveTo(X(m.x), T); ctx.lineTo(X(m.x), h - B); ctx.stroke(); ctx.setLineDash([]);
    if (m.y != null) { ctx.fillStyle = m.color; ctx.beginPath(); ctx.arc(X(m.x), Y(m.y), 4, 0, 2 * PI); ctx.fill(); }
    if (m.label) {
      const right = X(m.x) + 4 + ctx.measureText(m.label).width > w - R;
      ctx.fillStyle = m.color; ctx.textAlign = right ? "right" : "left"; ctx.textBaseline = "top";
      ctx.fillText(m.label, X(m.x) + (right ? -4 : 4), T + 2);
    }
  }
  if (cursor != null) { ctx.strokeStyle = "#222"; ctx.lineWidth = 1; ctx.beginPath(); ctx.moveTo(X(cursor), T); ctx.lineTo(X(cursor), h - B); ctx.stroke(); }
  let legendX = L + 8;
  ctx.textAlign = "left"; ctx.textBaseline = "middle";
  for (const l of lines.filter((l) => l.label)) {
    ctx.fillStyle = l.color; ctx.fillRect(legendX, 10, 14, 3);
    ctx.fillStyle = "#333"; ctx.fillText(l.label, legendX + 18, 11);
    legendX += 26 + ctx.measureText(l.label).width;
  }
}

function drawPlots() {
  if (!state.response) return;
  const s = series();
  const i = Number($("scrub").value);
  const walk = $("view").value === "walk";
  const m = walk ? state.response.walk.margin.whole : state.response.margin;
  const marks = [{ x: m.min_time, color: css("--zmp"), dash: [5, 4], label: `binding: ${m.min_kind} at ${m.min_time.toFixed(3)} s` }];
  plot("zmp-plot", {
    x: s.t, xlabel: walk ? "time t [s]" : "time from the step start t [s]", ylabel: "x [m]", cursor: s.t[i], marks,
    band: { lo: s.region_min, hi: s.region_max },
    lines: [
      { y: s.region_min, color: css("--region"), label: "region min" },
      { y: s.region_max, color: "#5b8f29", dash: [4, 3], label: "region max" },
      { y: s.zmp_x, color: css("--zmp"), width: 2, label: "ZMP x" },
      { y: s.hip_x, color: "#888", width: 1, dash: [2, 3], label: "hip x" },
    ],
  });
  plot("margin-plot", {
    x: s.t, xlabel: walk ? "time t [s]" : "time from the step start t [s]", ylabel: "margin [mm]", cursor: s.t[i],
    marks: [{ ...marks[0], y: m.min * 1000, label: `min ${mm(m.min)} mm` }],
    lines: [{ y: s.margin.map((v) => v * 1000), color: "#6f42c1", width: 2 }],
  });
}

function ramp(u) {
  const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  const x = Math.max(0, Math.min(1, u)) * (stops.length - 1);
  const n = Math.min(stops.length - 2, Math.floor(x)), f = x - n;
  const c = stops[n].map((v, k) => Math.round(v + f * (stops[n + 1][k] - v)));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

let mapGeometry = null;

function drawMap() {
  const r = state.response;
  if (!r || !r.search || !r.search.map) return;
  const map = r.search.map;
  const { ctx, w, h } = canvas("map");
  ctx.clearRect(0, 0, w, h);
  // Colours span [0, best] when some point is stable: every negative
  // margin (the ZMP leaves the region) takes the bottom colour.
  const vals = map.margin.flat().filter((v) => v != null);
  const hi = Math.max(...vals), lo = hi > 0 ? Math.max(0, Math.min(...vals)) : Math.min(...vals);
  const below = Math.min(...vals) < lo;
  const L = 62, R = 70, T = 10, B = 36;
  const side = Math.min(w - L - R, h - T - B);
  const ni = map.x_sd.length, nj = map.x_ed.length;
  const cw = side / nj, ch = side / ni;
  for (let a = 0; a < ni; a++) {
    for (let b = 0; b < nj; b++) {
      const v = map.margin[a][b];
      ctx.fillStyle = v == null ? "#c8c8c8" : ramp((v - lo) / (hi - lo || 1));
      ctx.fillRect(L + b * cw, T + a * ch, cw + 0.6, ch + 0.6);
    }
  }
  const X = (v) => L + ((v - map.x_ed[0]) / (map.x_ed[nj - 1] - map.x_ed[0] || 1)) * (side - cw) + cw / 2;
  const Y = (v) => T + ((v - map.x_sd[0]) / (map.x_sd[ni - 1] - map.x_sd[0] || 1)) * (side - ch) + ch / 2;
  ctx.fillStyle = "#555"; ctx.textAlign = "center"; ctx.textBaseline = "top";
  for (const v of ticks(map.x_ed[0], map.x_ed[nj - 1], 5)) ctx.fillText(fmt(v), X(v), T + side + 3);
  ctx.fillText("x_ed [m]", L + side / 2, T + side + 18);
  ctx.textAlign = "right"; ctx.textBaseline = "middle";
  for (const v of ticks(map.x_sd[0], map.x_sd[ni - 1], 5)) ctx.fillText(fmt(v), L - 4, Y(v));
  ctx.save(); ctx.translate(12, T + side / 2); ctx.rotate(-PI / 2); ctx.textAlign = "center"; ctx.fillText("x_sd [m]", 0, 0); ctx.restore();
  // the best point
  const bx = X(r.hip.x_ed), by = Y(r.hip.x_sd);
  for (const [color, width] of [["#000", 5], ["#fff", 2.5]]) {
    ctx.strokeStyle = color; ctx.lineWidth = width; ctx.beginPath();
    ctx.moveTo(bx - 8, by - 8); ctx.lineTo(bx + 8, by + 8); ctx.moveTo(bx + 8, by - 8); ctx.lineTo(bx - 8, by + 8); ctx.stroke();
  }
  // colour bar
  const cx = L + side + 14;
  for (let n = 0; n < 100; n++) { ctx.fillStyle = ramp(1 - n / 99); ctx.fillRect(cx, T + (n * side) / 100, 14, side / 100 + 1); }
  ctx.fillStyle = "#333"; ctx.textAlign = "left"; ctx.textBaseline = "top";
  ctx.fillText(`${mm(hi)}`, cx + 17, T); ctx.textBaseline = "bottom"; ctx.fillText(`${below ? "≤ " : ""}${mm(lo)}`, cx + 17, T + side);
  ctx.textBaseline = "middle"; ctx.fillText("mm", cx + 17, T + side / 2);
  mapGeometry = { L, T, cw, ch, ni, nj, map };
}

function mapCell(ev) {
  if (!mapGeometry) return null;
  const rect = $("map").getBoundingClientRect();
  const { L, T, cw, ch, ni, nj, map } = mapGeometry;
  const b = Math.floor((ev.clientX - rect.left - L) / cw), a = Math.floor((ev.clientY - rect.top - T) / ch);
  if (a < 0 || b < 0 || a >= ni || b >= nj) return null;
  return { x_sd: map.x_sd[a], x_ed: map.x_ed[b], margin: map.margin[a][b] };
}

function drawIterations() {
  const r = state.response;
  if (!r || !r.iterations) return;
  const its = r.iterations;
  const ms = [r.start_margin, ...its.map((it) => it.margin)].map((v) => v * 1000);
  plot("iter-plot", { x: ms.map((_, n) => n), xlabel: "iteration (0: the start)", ylabel: "margin [mm]", lines: [{ y: ms, color: "#6f42c1", width: 2 }] });
  $("iterations").tBodies[0].replaceChildren(
    el("tr", {}, el("td", {}, "start"), el("td", {}, mm(r.start_margin)), el("td", {}, ""), el("td", {}, "")),
    ...its.map((it, n) => el("tr", {}, el("td", {}, String(n + 1)), el("td", {}, mm(it.margin)), el("td", {}, mm(it.step)), el("td", {}, mm(it.trust_radius)))));
}

/// What follows the clock: the sagittal view and plots, and in 3-D the top
/// view and the frontal plane.
function drawMoving() {
  drawStick();
  drawPlots();
  drawTop();
  drawFrontal();
}

function drawAll() {
  drawMoving();
  drawMap();
  drawIterations();
}

// ---- playing the walk

function frame(now) {
  if (!state.playing) return;
  const s = series();
  const dt = state.last == null ? 0 : (now - state.last) / 1000;
  state.last = now;
  let t = state.time + dt * Number($("speed").value);
  const t0 = s.t[0], t1 = s.t[s.t.length - 1];
  if (t > t1) t = t0 + ((t - t0) % (t1 - t0 || 1));
  setTime(t);
  drawMoving();
  requestAnimationFrame(frame);
}

function play(on) {
  state.playing = on;
  state.last = null;
  $("play").textContent = on ? "Pause" : "Play";
  $("play").setAttribute("aria-pressed", String(on));
  if (on) requestAnimationFrame(frame);
}

// ---- wiring

function start() {
  buildForm();
  const op = loadState();
  refreshForm();
  const edited = (ev) => {
    const path = ev.target.name;
    if (path) { ev.target.removeAttribute("aria-invalid"); const e = $("err-" + ev.target.id); if (e) e.textContent = ""; }
    refreshForm();
    saveState();
    if (state.response) drawStick();
  };
  $("inputs").addEventListener("input", edited);
  $("inputs").addEventListener("change", edited);
  $("inputs").addEventListener("submit", (ev) => { ev.preventDefault(); run("plan"); });
  document.querySelectorAll(".actions button[data-op]").forEach((b) => b.addEventListener("click", () => run(b.dataset.op)));
  $("run-export").addEventListener("click", exportFiles);
  $("play").addEventListener("click", () => play(!state.playing));
  $("scrub").addEventListener("input", () => {
    const s = series();
    setTime(s.t[Number($("scrub").value)]);
    drawMoving();
  });
  $("view").addEventListener("change", () => { saveState(); render(); });
  $("map").addEventListener("mousemove", (ev) => {
    const c = mapCell(ev);
    $("map-hover").textContent = c ? `x_sd ${c.x_sd.toFixed(4)} m, x_ed ${c.x_ed.toFixed(4)} m: ${c.margin == null ? "infeasible" : mm(c.margin) + " mm"} (click to evaluate this point)` : "";
  });
  $("map").addEventListener("click", (ev) => {
    const c = mapCell(ev);
    if (!c) return;
    input("hip.x_sd").value = c.x_sd;
    input("hip.x_ed").value = c.x_ed;
    run("evaluate");
  });
  let resize = null;
  window.addEventListener("resize", () => { clearTimeout(resize); resize = setTimeout(drawAll, 100); });
  if (op === "evaluate" || op === "plan" || op === "optimise") run(op);
}

start();
