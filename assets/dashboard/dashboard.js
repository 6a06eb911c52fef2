// basplan dashboard: plan a request, plot the plan (the paper's Figs. 2-8: path, error,
// joint angles, joint velocities against their limits), list stored plans, and watch a
// live stream. Talks only to this server's own API; uPlot is vendored (assets/uplot).
"use strict";

const $ = (id) => document.getElementById(id);
const COLORS = ["#1f6feb", "#d1242f", "#1a7f37", "#8250df", "#bf8700", "#0598bc", "#cf222e", "#57606a"];
const state = { plan: null, charts: {}, live: null, presets: {} };
window.basplan = state;

/** Request headers, with the bearer token if one was typed. */
function headers(extra) {
  const h = Object.assign({}, extra);
  const token = $("token").value.trim();
  if (token) h.Authorization = "Bearer " + token;
  return h;
}

/** A problem+json (or any failed answer) as an Error carrying the problem. */
async function failure(resp) {
  let problem;
  try {
    problem = await resp.json();
  } catch (_) {
    problem = { status: resp.status, title: resp.statusText, detail: "" };
  }
  const err = new Error(problem.detail || problem.title);
  err.problem = problem;
  return err;
}

async function api(method, path, body) {
  const init = { method, headers: headers({ Accept: "application/json" }) };
  if (body !== undefined) {
    init.headers["Content-Type"] = "application/json";
    init.body = body;
  }
  const resp = await fetch(path, init);
  if (!resp.ok) throw await failure(resp);
  return resp.json();
}

function showProblem(problem) {
  const box = $("problem");
  box.replaceChildren();
  if (!problem) {
    box.hidden = true;
    return;
  }
  const head = document.createElement("b");
  head.textContent = `${problem.status || ""} ${problem.title || "Error"}`;
  box.append(head, document.createTextNode("\n" + (problem.detail || "")));
  for (const e of problem.errors || []) {
    const line = document.createElement("div");
    line.className = "mono field-error";
    line.dataset.pointer = e.pointer;
    line.textContent = `${e.pointer}: ${e.message}`;
    box.append(line);
  }
  box.hidden = false;
}

// ---- the request editor -------------------------------------------------------------

async function loadPresets() {
  for (const name of ["case1", "case2", "scara", "pose"]) {
    const resp = await fetch(`/dashboard/examples/${name}.json`);
    state.presets[name] = await resp.text();
  }
  $("request").value = state.presets[$("preset").value];
}

async function planRequest() {
  showProblem(null);
  let body;
  try {
    body = JSON.stringify(JSON.parse($("request").value));
  } catch (e) {
    showProblem({ title: "Not JSON", detail: "The request is not valid JSON: " + e.message });
    return;
  }
  $("plan").disabled = true;
  try {
    const plan = await api("POST", "/v1/plans", body);
    render(plan);
    refreshPlans();
  } catch (e) {
    showProblem(e.problem || { title: "Request failed", detail: e.message });
  } finally {
    $("plan").disabled = false;
  }
}

// ---- stored plans -------------------------------------------------------------------

async function refreshPlans() {
  let list;
  try {
    list = await api("GET", "/v1/plans");
  } catch (e) {
    showProblem(e.problem || { title: "Could not list plans", detail: e.message });
    return;
  }
  const body = $("plans").tBodies[0];
  body.replaceChildren();
  for (const p of list) {
    const tr = body.insertRow();
    tr.dataset.id = p.id;
    for (const v of [p.id.slice(0, 8) + "…", p.robot, p.algorithm, p.samples, p.max_error.toExponential(3)]) {
      tr.insertCell().textContent = v;
    }
    const open = document.createElement("button");
    open.className = "small";
    open.textContent = "Open";
    open.onclick = async () => {
      try {
        render(await api("GET", `/v1/plans/${p.id}`));
      } catch (e) {
        showProblem(e.problem || { title: "Could not open", detail: e.message });
      }
    };
    tr.insertCell().append(open);
  }
}

// ---- plots --------------------------------------------------------------------------

const SUMMARY = [
  ["approach_duration", "approach to the path's start (s)", (s) => s.approach?.duration],
  ["max_error", "max position error (m)", (s) => s.max_error],
  ["steady_max_error", "steady-state max error (m)", (s) => s.steady_state.max_error],
  ["steady_from", "steady state from (s)", (s) => s.steady_state.from_t],
  ["mean_error", "mean position error (m)", (s) => s.mean_error],
  ["max_velocity_ratio", "max |velocity| / limit", (s) => s.max_velocity_ratio],
  ["velocity_violations", "velocity-limit violations", (s) => s.velocity_violations],
  ["flagged_samples", "samples outside the error band", (s) => s.flagged_samples],
  ["max_acceleration_ratio", "motion: max |acceleration| / limit", (s) => s.max_acceleration_ratio],
  ["max_jerk_ratio", "motion: max |jerk| / limit", (s) => s.max_jerk_ratio],
  ["path_deviation", "motion: max distance from the path (m)", (s) => s.path_deviation],
  ["max_orientation_error", "max orientation error (rad)", (s) => s.orientation?.max_error],
  ["steady_max_orientation_error", "steady-state max orientation error (rad)",
    (s) => s.orientation?.steady_state_max_error],
  ["min_limit_margin", "closest to a position limit (share of range)", (s) => s.min_limit_margin],
  ["total_joint_travel", "total joint travel", (s) => s.total_joint_travel],
  ["rms_joint_acceleration", "RMS joint acceleration (rad/s²)", (s) => s.rms_joint_acceleration],
  ["fk_evaluations", "FK evaluations", (s) => s.fk_evaluations],
  ["solve_ms", "solve time (ms)", (s) => s.solve_ms],
];

function format(v) {
  if (!Number.isFinite(v)) return String(v);
  if (Number.isInteger(v)) return v.toLocaleString("en");
  return Math.abs(v) < 1e-2 ? v.toExponential(3) : v.toPrecision(4);
}

function renderSummary(plan) {
  const body = $("summary").tBodies[0];
  body.replaceChildren();
  const s = plan.summary;
  // What a gateway must know first: whether the robot can run the motion at all, and
  // whether the plan misses the path anywhere.
  const verdict = s.executable
    ? (s.flagged_samples > 0 ? `executable; ${s.flagged_samples} samples miss the path` : "executable")
    : `NOT EXECUTABLE from t = ${format(s.not_executable.t)} s: ${s.not_executable.reason}`;
  const status = body.insertRow();
  status.className = s.executable && s.flagged_samples === 0 ? "verdict ok" : "verdict bad";
  status.insertCell().textContent = "motion";
  const cell = status.insertCell();
  cell.dataset.field = "executable";
  cell.dataset.value = String(s.executable);
  cell.textContent = verdict;
  const rows = [["robot", "robot", plan.robot], ["algorithm", "algorithm", plan.algorithm],
    ["samples", "samples", plan.samples.length]];
  // A figure the plan does not have (no orientation asked) is left out, not shown empty.
  for (const [field, label, get] of SUMMARY) {
    const value = get(s);
    if (value != null) rows.push([field, label, value]);
  }
  for (const [field, label, value] of rows) {
    const tr = body.insertRow();
    tr.insertCell().textContent = label;
    const td = tr.insertCell();
    td.dataset.field = field;
    td.dataset.value = String(value);
    td.textContent = typeof value === "number" ? format(value) : value;
  }
  for (const w of plan.warnings || []) {
    const tr = body.insertRow();
    tr.insertCell().textContent = "warning";
    tr.insertCell().textContent = w;
  }
}

/** Target (dashed) and achieved (solid) path projected on axes (ax, ay). */
function drawPath(canvas, samples, ax, ay, names) {
  const ctx = canvas.getContext("2d");
  const W = canvas.width, H = canvas.height, pad = 48;
  ctx.clearRect(0, 0, W, H);
  const pts = samples.flatMap((s) => [s.target, s.position]);
  let [x0, x1, y0, y1] = [Infinity, -Infinity, Infinity, -Infinity];
  for (const p of pts) {
    x0 = Math.min(x0, p[ax]); x1 = Math.max(x1, p[ax]);
    y0 = Math.min(y0, p[ay]); y1 = Math.max(y1, p[ay]);
  }
  const span = Math.max(x1 - x0, y1 - y0, 1e-6);
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, half = span / 2 * 1.08;
  const scale = Math.min(W - 2 * pad, H - 2 * pad) / (2 * half);
  const px = (v) => W / 2 + (v - cx) * scale;
  const py = (v) => H / 2 - (v - cy) * scale;
  ctx.strokeStyle = "#c9d0da"; ctx.fillStyle = "#5b6475"; ctx.font = "11px system-ui";
  ctx.strokeRect(pad / 2, pad / 2, W - pad, H - pad);
  ctx.fillText(`${names[0]} (m): ${format(cx - half)} … ${format(cx + half)}`, pad / 2, H - 6);
  ctx.save(); ctx.translate(12, H - pad / 2); ctx.rotate(-Math.PI / 2);
  ctx.fillText(`${names[1]} (m): ${format(cy - half)} … ${format(cy + half)}`, 0, 0); ctx.restore();
  const line = (key, color, dash) => {
    ctx.beginPath(); ctx.setLineDash(dash); ctx.strokeStyle = color; ctx.lineWidth = 1.5;
    samples.forEach((s, i) => (i ? ctx.lineTo : ctx.moveTo).call(ctx, px(s[key][ax]), py(s[key][ay])));
    ctx.stroke(); ctx.setLineDash([]);
  };
  line("target", "#8c959f", [6, 4]);
  line("position", COLORS[0], []);
}

function chart(id, series, data, scales, yLabel, yValues) {
  if (state.charts[id]) state.charts[id].destroy();
  const el = $(id);
  const opts = {
    width: Math.max(el.clientWidth || 0, 320), height: 240,
    scales: Object.assign({ x: { time: false } }, scales || {}),
    series: [{ label: "t (s)" }].concat(series),
    axes: [{ label: "t (s)" }, Object.assign({ label: yLabel, size: 70 }, yValues ? { values: yValues } : {})],
    legend: { live: true },
  };
  state.charts[id] = new uPlot(opts, data, el);
  return state.charts[id];
}

// Joint series with their units: revolute joints are in rad, prismatic ones in m. A
// robot mixing both gets the unit in each legend entry and both on the axis.
function jointSeries(names, units) {
  const u = units && units.length === names.length ? units : names.map(() => "rad");
  const mixed = u.some((x) => x !== u[0]);
  return {
    series: names.map((n, i) => ({ label: mixed ? `${n} (${u[i]})` : n, stroke: COLORS[i % COLORS.length] })),
    axis: mixed ? [...new Set(u)].join(", ") : u[0] || "rad",
    units: u,
  };
}

// A symmetric range that shows the data: out to the limit when the data reaches a fifth
// of it, else the data's own span, with the limit off scale (its legend says so).
function symmetric(values, limits) {
  const m = values.reduce((a, v) => Math.max(a, Math.abs(v)), 0);
  const l = limits.reduce((a, v) => Math.max(a, Math.abs(v)), 0);
  const r = m >= 0.2 * l ? 1.1 * l : 1.25 * m || l || 1;
  return { scales: { y: { range: () => [-r, r] } }, offScale: r < l, limit: l };
}

// A range that holds the data and both position limits (the point is where the joint is
// in its range); a continuous joint has none and is scaled to its data.
function withLimits(values, lo, hi) {
  if (lo == null || hi == null) return null;
  const a = Math.min(lo, ...values), b = Math.max(hi, ...values), pad = 0.05 * (b - a || 1);
  return { y: { range: () => [a - pad, b + pad] } };
}

// The joint nearest its velocity limit over the plan.
function busiestJoint(plan) {
  let best = 0, ratio = -1;
  for (const s of plan.samples) {
    s.velocities.forEach((v, i) => {
      const r = Math.abs(v) / s.velocity_limit[i];
      if (r > ratio) [best, ratio] = [i, r];
    });
  }
  return best;
}

// One joint over the samples: its position between its limits, its velocity with the
// limit in force at each sample, its acceleration with the executable motion's limit.
function renderJoint(plan) {
  const i = Number($("velocity-joint").value || 0);
  const unit = jointSeries(plan.joint_names, plan.joint_units).units[i];
  const name = plan.joint_names[i];
  const t = plan.samples.map((s) => s.t);
  $("position-unit").textContent = unit;
  $("velocity-unit").textContent = `${unit}/s`;
  $("acceleration-unit").textContent = `${unit}/s²`;
  const q = plan.samples.map((s) => s.joints[i]);
  const lo = plan.motion.min_positions[i], hi = plan.motion.max_positions[i];
  const bounds = lo == null ? [] : [
    { label: `lower limit ${format(lo)}`, stroke: "#d1242f", dash: [6, 4] },
    { label: `upper limit ${format(hi)}`, stroke: "#d1242f", dash: [6, 4] }];
  chart("chart-position", [{ label: `${name} position`, stroke: COLORS[0] }].concat(bounds),
    [t, q].concat(lo == null ? [] : [t.map(() => lo), t.map(() => hi)]), withLimits(q, lo, hi), unit);
  const rate = (id, values, lim, what, per) => {
    const view = symmetric(values, lim);
    const off = view.offScale ? ` (${format(view.limit)}, off scale)` : "";
    chart(id, [
      { label: `${name} ${what}`, stroke: COLORS[0] },
      { label: `+limit${off}`, stroke: "#d1242f", dash: [6, 4] },
      { label: "−limit", stroke: "#d1242f", dash: [6, 4] },
    ], [t, values, lim, lim.map((x) => -x)], view.scales, `${unit}/${per}`);
  };
  rate("chart-velocity", plan.samples.map((s) => s.velocities[i]),
    plan.samples.map((s) => s.velocity_limit[i]), "velocity", "s");
  const a = plan.motion.max_accelerations[i];
  rate("chart-acceleration", plan.samples.map((s) => s.accelerations[i]),
    plan.samples.map(() => a), "acceleration", "s²");
}

/** The units of a set of joints for a caption: `rad`, or `rad, m` for a mixed robot. */
function unitCaption(units) {
  return [...new Set(units && units.length ? units : ["rad"])].join(", ");
}

/** The orientation error beside the position error, when the plan asks an orientation. */
function renderOrientation(plan, t, exp) {
  const o = plan.summary.orientation;
  $("orientation-figure").hidden = !o;
  if (!o) {
    if (state.charts["chart-orientation"]) state.charts["chart-orientation"].destroy();
    delete state.charts["chart-orientation"];
    return;
  }
  const err = plan.samples.map((s) => (s.orientation_error > 0 ? s.orientation_error : null));
  const band = plan.samples.map(() => o.orientation_band);
  chart("chart-orientation", [{ label: "orientation error", stroke: COLORS[3] },
    { label: `band ${format(o.orientation_band)}`, stroke: "#1a7f37", dash: [6, 4] }],
  [t, err, band], { y: { distr: 3 } }, "rad", exp);
}

function render(plan) {
  const switched = !state.plan || state.plan.id !== plan.id;
  state.plan = plan;
  // The live panel belongs to the plan it streams: another plan clears it.
  if (state.live && state.live.planId !== plan.id) resetLive();
  $("plan-id").textContent = plan.id || "(not stored)";
  $("plan-id").dataset.id = plan.id || "";
  renderSummary(plan);
  drawPath($("path-xy"), plan.samples, 0, 1, ["X", "Y"]);
  drawPath($("path-xz"), plan.samples, 0, 2, ["X", "Z"]);
  const t = plan.samples.map((s) => s.t);
  // A log scale has no zero: an exact hit is drawn as a gap.
  const err = plan.samples.map((s) => (s.error > 0 ? s.error : null));
  const band = plan.samples.map(() => plan.summary.error_band);
  const exp = (u, vals) => vals.map((v) => (v == null ? "" : v.toExponential(0)));
  chart("chart-error", [{ label: "error", stroke: COLORS[1] },
    { label: `band ${format(plan.summary.error_band)}`, stroke: "#1a7f37", dash: [6, 4] }],
  [t, err, band], { y: { distr: 3 } }, "m", exp);
  renderOrientation(plan, t, exp);
  const joints = jointSeries(plan.joint_names, plan.joint_units);
  $("joints-unit").textContent = unitCaption(plan.joint_units);
  chart("chart-joints", joints.series,
    [t].concat(plan.joint_names.map((_, i) => plan.samples.map((s) => s.joints[i]))), null, joints.axis);
  const sel = $("velocity-joint");
  if (switched || sel.options.length !== plan.joint_names.length) {
    sel.replaceChildren(...plan.joint_names.map((n, i) => new Option(n, String(i))));
    sel.value = String(busiestJoint(plan));
  }
  renderJoint(plan);
  $("stream-stored").disabled = !plan.id;
}

// ---- live streams -------------------------------------------------------------------

function liveChart(live, names, units) {
  live.t = [];
  live.q = names.map(() => []);
  const joints = jointSeries(names, units);
  $("live-unit").textContent = unitCaption(units);
  chart("chart-live", joints.series, [[]].concat(names.map(() => [])), null, joints.axis);
}

function setLive(field, value) {
  $(field).textContent = value;
}

function onEvent(live, ev) {
  if (live.reset) return;
  const now = performance.now();
  if (ev.type === "header") {
    live.start = now; live.lead = ev.lead; live.total = ev.setpoints;
    live.count = 0; live.late = 0; live.planId = ev.plan_id;
    setLive("live-state", "streaming");
    liveChart(live, ev.joint_names, ev.units && ev.units.per_joint);
    return;
  }
  const batch = ev.type === "setpoints" ? ev.setpoints : ev.type === "end" ? [ev.setpoint] : [];
  for (const sp of batch) {
    live.count += 1;
    live.last = sp;
    if (now > live.start + (live.lead + sp.t) * 1000) live.late += 1;
    live.t.push(sp.t);
    sp.joints.forEach((q, i) => live.q[i].push(q));
  }
  if (ev.type === "end") setLive("live-state", "ended at rest");
  if (ev.type === "abort") {
    setLive("live-state", "aborted");
    setLive("live-abort", `${ev.reason}: ${ev.detail}`);
  }
}

function paintLive() {
  const live = state.live;
  if (!live) return;
  if (live.last) {
    setLive("live-count", live.count);
    setLive("live-seq", `${live.last.seq} / ${live.total - 1}`);
    const ahead = live.start + (live.lead + live.last.t) * 1000 - performance.now();
    setLive("live-lead-now", ahead.toFixed(1));
    setLive("live-late", live.late);
    const c = state.charts["chart-live"];
    if (c && live.drawn !== live.count) {
      c.setData([live.t].concat(live.q));
      live.drawn = live.count;
    }
  }
  if (!live.done) requestAnimationFrame(paintLive);
}

const LIVE_IDLE = [["live-state", "idle"], ["live-count", "0"], ["live-seq", "–"],
  ["live-lead-now", "–"], ["live-late", "0"], ["live-abort", "–"]];

/** Stops the stream in progress, if any, and empties the live panel. */
function resetLive() {
  const live = state.live;
  if (live && !live.done) {
    live.reset = true;
    live.controller.abort();
  }
  state.live = null;
  for (const [f, v] of LIVE_IDLE) setLive(f, v);
  if (state.charts["chart-live"]) {
    state.charts["chart-live"].destroy();
    delete state.charts["chart-live"];
  }
  $("live-unit").textContent = "rad";
  $("stream-stop").disabled = true;
}

async function startStream(kind) {
  if (state.live && !state.live.done) {
    state.live.reset = true;
    state.live.controller.abort();
  }
  const interval = $("live-interval").value, lead = $("live-lead").value;
  const pace = $("live-pace").value;
  const query = `interval=${encodeURIComponent(interval)}&lead=${encodeURIComponent(lead)}&pace=${pace}`;
  const controller = new AbortController();
  const live = { controller, done: false, count: 0, late: 0, total: 0 };
  if (kind === "stored") live.planId = state.plan.id;
  state.live = live;
  for (const [f, v] of LIVE_IDLE) setLive(f, v);
  setLive("live-state", "connecting");
  $("stream-stop").disabled = false;
  const init = { signal: controller.signal, headers: headers({ Accept: "application/x-ndjson" }) };
  let path;
  if (kind === "stored") {
    path = `/v1/plans/${state.plan.id}/stream?${query}`;
  } else {
    path = `/v1/streams?${query}`;
    init.method = "POST";
    init.headers["Content-Type"] = "application/json";
    init.body = $("request").value;
  }
  requestAnimationFrame(paintLive);
  try {
    const resp = await fetch(path, init);
    if (!resp.ok) throw await failure(resp);
    const reader = resp.body.getReader();
    const decoder = new TextDecoder();
    let text = "";
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      text += decoder.decode(value, { stream: true });
      let nl;
      while ((nl = text.indexOf("\n")) >= 0) {
        const line = text.slice(0, nl);
        text = text.slice(nl + 1);
        if (line) onEvent(live, JSON.parse(line));
      }
    }
    if (kind === "live") refreshPlans();
  } catch (e) {
    if (live.reset) {
      // Replaced or cleared: the panel is no longer this stream's.
    } else if (e.name === "AbortError") {
      setLive("live-state", "stopped here");
    } else {
      setLive("live-state", "failed");
      showProblem(e.problem || { title: "Stream failed", detail: e.message });
    }
  } finally {
    live.done = true;
    if (state.live === live) {
      paintLive();
      $("stream-stop").disabled = true;
    }
  }
}

// ---- wiring -------------------------------------------------------------------------

$("token").value = localStorage.getItem("basplan-token") || "";
$("token").addEventListener("change", () => localStorage.setItem("basplan-token", $("token").value));
$("preset").addEventListener("change", () => { $("request").value = state.presets[$("preset").value]; });
$("plan").addEventListener("click", planRequest);
$("refresh").addEventListener("click", refreshPlans);
$("velocity-joint").addEventListener("change", () => state.plan && renderJoint(state.plan));
$("stream-stored").addEventListener("click", () => startStream("stored"));
$("stream-live").addEventListener("click", () => startStream("live"));
$("stream-stop").addEventListener("click", () => state.live && state.live.controller.abort());
window.addEventListener("resize", () => state.plan && render(state.plan));
loadPresets().then(refreshPlans);
