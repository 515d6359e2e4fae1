// The scope page's charts: a running rig's (WebSocket /live), or a finished run folder's (its
// CSV files), by dygraphs; time is CLOCK_MONOTONIC (stamp_ns) from the first sample shown, so
// that both processes' samples share one axis. Its console: console.js. A module (its top
// level may wait): the names the rig defines once, from the server.
import {signalCharts} from "./signals.js";

const NAMES = await (await fetch("api/names")).json();
const THETA = NAMES.theta;
const PHASES = Object.entries(NAMES.phases).sort((a, b) => a[1] - b[1]).map(e => e[0]);

// Each chart: its series, each from one side's column, scaled.
const CHARTS = [
  {id: "position", title: "position and reference (mm)", series: [
    ["x1 (plant, true)", "plant", "x1_m", 1e3], ["x_d (controller)", "controller", "x_d_m", 1e3]]},
  {id: "error", title: "tracking error (um)", series: [
    ["x_d - x1 measured, at the sample's instant (controller)", "controller", "error_measured_m", 1e6],
    ["x_d - x1 true, at the controller's instant", "controller", r => trueError(r), 1e6]]},
  {id: "pressure", title: "load pressure (MPa)", series: [
    ["p_L (plant, true)", "plant", "x3_pa", 1e-6], ["p_L (controller, measured)", "controller", "x3_pa", 1e-6]]},
  {id: "current", title: "valve current (mA)", series: [
    ["commanded (controller)", "controller", "u_ma", 1], ["received (plant)", "plant", "u_command_ma", 1],
    ["applied (plant)", "plant", "u_applied_ma", 1]]},
  {id: "theta", title: "theta estimate, relative error against the plant's true theta (%)",
   series: THETA.map(t => [t, "controller", t, 100])},
  {id: "latency", title: "wake-up latency (us)", series: [
    ["plant", "plant", "latency_us", 1], ["controller", "controller", "latency_us", 1]]},
  {id: "histogram", title: "wake-up latency histogram (samples shown; us)", histogram: true},
  {id: "phase", title: `controller phase (${PHASES.map((p, i) => `${i} ${p}`).join(", ")}), plant safe state`,
   series: [["phase", "controller", "phase", 1], ["plant safe", "plant", "safe", 1]]},
];

const state = {
  columns: {plant: [], controller: []},
  rows: {plant: [], controller: []},
  base: null, paused: false, windowS: 10, live: true, dirty: false, attached: {},
  thetaTrue: null, counts: {plant: 0, controller: 0}, changeTimes: [],
};
const charts = {};
const panels = {};  // each chart's panel, by its id; the run's own signals' charts: signals.js
const {addLawChart, addSignalCharts} = signalCharts({state, charts, panels, CHARTS, buildChart, schedule,
                                                     sensorColumns: NAMES.sensor_columns});

function col(side, name) { return state.columns[side].indexOf(name); }

function build() {
  for (const c of CHARTS) buildChart(c);
}

function buildChart(c) {
  const main = document.getElementById("charts");
  {
    const panel = document.createElement("div");
    panel.className = "panel";
    panel.innerHTML = `<h2>${c.title}</h2><div class="chart" id="c-${c.id}"></div><div class="pick"></div>`;
    main.appendChild(panel);
    panels[c.id] = panel;
    const labels = c.histogram ? ["latency_us", "plant", "controller"] : ["t_s"].concat(c.series.map(s => s[0]));
    const g = new Dygraph(panel.querySelector(".chart"), [[0].concat(labels.slice(1).map(() => null))], {
      labels, connectSeparatedPoints: true, legend: "always", labelsSeparateLines: false,
      stepPlot: !!c.histogram, logscale: !!c.histogram, strokeWidth: 1.5, drawPoints: false,
      xlabel: c.histogram ? "latency (us)" : "time (s)", animatedZooms: false,
      axes: {y: {axisLabelWidth: 64}},
      // A dashed line where a live or scheduled change was applied (the controller's column).
      underlayCallback: c.histogram ? undefined : (ctx, area, g) => {
        ctx.save();
        ctx.strokeStyle = "#c60";
        ctx.setLineDash([4, 3]);
        for (const t of state.changeTimes) {
          const x = g.toDomXCoord(t);
          if (x < area.x || x > area.x + area.w) continue;
          ctx.beginPath();
          ctx.moveTo(x, area.y);
          ctx.lineTo(x, area.y + area.h);
          ctx.stroke();
        }
        ctx.restore();
      },
    });
    charts[c.id] = g;
    // Pick signals: a box per series.
    const pick = panel.querySelector(".pick");
    labels.slice(1).forEach((name, i) => {
      const l = document.createElement("label");
      l.innerHTML = `<input type="checkbox" checked> ${name}`;
      l.querySelector("input").onchange = e => g.setVisibility(i, e.target.checked);
      pick.appendChild(l);
    });
  }
}

// The plant's true x1 at instant t_ns (CLOCK_MONOTONIC; the sample clock in lock-step), by
// cubic Hermite between the plant rows around it, from their positions and velocities: the
// rows are decimated, and a straight line between them would be off by micrometres.
function plantX1At(tNs) {
  const rows = state.rows.plant;
  const ti = col("plant", "instant_ns"), xi = col("plant", "x1_m"), vi = col("plant", "x2_m_s");
  if (ti < 0 || xi < 0 || vi < 0 || rows.length < 2) return null;
  let lo = 0, hi = rows.length - 1;
  if (tNs < rows[lo][ti] || tNs > rows[hi][ti]) return null;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (rows[mid][ti] <= tNs) lo = mid; else hi = mid;
  }
  const a = rows[lo], b = rows[hi];
  const h = (b[ti] - a[ti]) / 1e9;
  if (!(h > 0)) return a[xi];
  const s = (tNs - a[ti]) / 1e9 / h;
  const h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
  const h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
  return h00 * a[xi] + h10 * h * a[vi] + h01 * b[xi] + h11 * h * b[vi];
}

// The true tracking error, as the summary computes it: the reference at the controller's
// instant against the plant's true position there.
function trueError(r) {
  const x1 = plantX1At(r[col("controller", "instant_ns")]);
  return x1 === null ? null : r[col("controller", "x_d_m")] - x1;
}

function timeOf(side, row) {
  const s = col(side, "stamp_ns");
  return row[s] / 1e9;
}

// Rows of one chart: each side's samples at their own times, nulls for the other series.
function chartRows(c, t0, t1) {
  const out = [];
  c.series.forEach(([, side, name, scale], k) => {
    // A column by name, or a value derived from a row.
    const derived = typeof name === "function";
    const i = derived ? 0 : col(side, name);
    if (i < 0) return;
    for (const r of state.rows[side]) {
      const t = timeOf(side, r) - state.base;
      if (t < t0 || t > t1) continue;
      let v = derived ? name(r) : r[i];
      if (c.id === "theta") {
        if (!state.thetaTrue) continue;
        v = (v / state.thetaTrue[k] - 1.0);
      }
      const row = new Array(c.series.length + 1).fill(null);
      row[0] = t;
      row[k + 1] = v === null ? null : v * scale;
      out.push(row);
    }
  });
  out.sort((a, b) => a[0] - b[0]);
  return out;
}

function histogramRows() {
  const bins = 50, width = 20;  // 0..1000 us in 20 us bins, the last holds all later
  const h = {plant: new Array(bins).fill(0), controller: new Array(bins).fill(0)};
  for (const side of ["plant", "controller"]) {
    const i = col(side, "latency_us");
    if (i < 0) continue;
    for (const r of state.rows[side]) h[side][Math.min(bins - 1, Math.max(0, Math.floor(r[i] / width)))]++;
  }
  return h.plant.map((n, b) => [b * width, n || null, h.controller[b] || null]);
}

function updateThetaTrue() {
  const rows = state.rows.plant;
  if (!rows.length) return;
  const last = rows[rows.length - 1];
  const idx = THETA.map(t => col("plant", t));
  if (idx.every(i => i >= 0)) state.thetaTrue = idx.map(i => last[i]);
}

function status() {
  const s = [];
  s.push(`source <b>${state.live ? "live rig" : "run " + document.getElementById("run").value}</b>`);
  for (const side of ["plant", "controller"]) {
    const rows = state.rows[side];
    const att = state.live ? (state.attached[side] ? "attached" : "<span class=bad>not attached</span>") : "";
    const lat = col(side, "latency_us");
    const exec = col(side, "exec_us");
    let stalls = 0, overruns = 0;
    for (const r of rows) {
      if (r[lat] > 1000) stalls++;
      if (r[lat] + r[exec] > 1000) overruns++;
    }
    s.push(`${side} ${att} <b>${state.counts[side]}</b> samples, late > 1 period <b>${stalls}</b>, ` +
           `overruns <b>${overruns}</b> (of ${rows.length} shown)`);
    if (rows.length && col(side, "wire_stale_reads") >= 0) {
      const last = rows[rows.length - 1];
      s.push(`${side}'s wire: held reads <b>${last[col(side, "wire_stale_reads")]}</b>, ` +
             `frames lost <b>${last[col(side, "wire_lost_frames")]}</b>, ` +
             `errors <b>${last[col(side, "wire_errors")]}</b>`);
    }
  }
  const c = state.rows.controller;
  if (c.length) {
    const last = c[c.length - 1];
    s.push(`controller phase <b>${PHASES[last[col("controller", "phase")]] || "?"}</b>`);
    s.push(`sensor age <b>${last[col("controller", "sensor_age_us")].toFixed(0)} us</b>`);
    if (col("controller", "changes") >= 0) s.push(`changes applied <b>${last[col("controller", "changes")]}</b>`);
  }
  const p = state.rows.plant;
  if (p.length) {
    const last = p[p.length - 1];
    s.push(`plant <b>${last[col("plant", "safe")] ? "<span class=bad>safe state</span>" : "in operation"}</b>`);
    s.push(`loop latency <b>${(last[col("plant", "loop_latency_us")] || 0).toFixed(0)} us</b>`);
  }
  document.getElementById("status").innerHTML = s.map(x => `<span>${x}</span>`).join("");
}

function redraw() {
  state.dirty = false;
  if (state.base === null) return;
  let tmax = -Infinity;
  for (const side of ["plant", "controller"]) {
    const r = state.rows[side];
    if (r.length) tmax = Math.max(tmax, timeOf(side, r[r.length - 1]) - state.base);
  }
  if (!isFinite(tmax)) return;
  const t0 = state.live ? tmax - state.windowS : -Infinity;
  updateThetaTrue();
  state.changeTimes = [];
  const ch = col("controller", "changes");
  if (ch >= 0) {
    let prev = null;
    for (const r of state.rows.controller) {
      if (prev !== null && r[ch] > prev) state.changeTimes.push(timeOf("controller", r) - state.base);
      prev = r[ch];
    }
  }
  for (const c of CHARTS) {
    const rows = c.histogram ? histogramRows() : chartRows(c, t0, tmax);
    if (rows.length) charts[c.id].updateOptions({file: rows});
  }
  status();
}

function schedule() {
  if (!state.dirty && !state.paused) {
    state.dirty = true;
    requestAnimationFrame(redraw);
  }
}

function keep(side) {
  // Live: the last 20 s of each side.
  const rows = state.rows[side];
  if (rows.length > 2000) rows.splice(0, rows.length - 2000);
}

function onMessage(m) {
  if (!state.live) return;
  if (m.type === "hello") {
    for (const side of ["plant", "controller"]) {
      state.columns[side] = m[side].columns;
      state.rows[side] = m[side].rows;
      state.attached[side] = m[side].attached;
      state.counts[side] = m[side].rows.length;
    }
    state.base = null;
    addLawChart();
    addSignalCharts();
  } else if (m.type === "data") {
    for (const side of ["plant", "controller"]) {
      for (const r of m[side]) state.rows[side].push(r);
      state.counts[side] += m[side].length;
      keep(side);
    }
  }
  if (state.base === null) {
    for (const side of ["plant", "controller"]) {
      if (state.rows[side].length && col(side, "stamp_ns") >= 0) {
        const t = timeOf(side, state.rows[side][0]);
        state.base = state.base === null ? t : Math.min(state.base, t);
      }
    }
  }
  if (m.type === "hello") document.getElementById("source").textContent = `rig instance ${m.instance}`;
  schedule();
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/live`);
  ws.onmessage = e => onMessage(JSON.parse(e.data));
  ws.onclose = () => {
    document.getElementById("source").innerHTML = "<span class=bad>scope server gone, retrying</span>";
    setTimeout(connect, 1000);
  };
}

function parseCsv(text) {
  const lines = text.trim().split("\n");
  const columns = lines[0].split(",");
  const rows = lines.slice(1).map(l => l.split(",").map(v => (v === "nan" || v === "-nan") ? null : Number(v)));
  return {columns, rows};
}

async function showRun(name) {
  state.live = !name;
  if (state.live) {
    state.rows = {plant: [], controller: []};
    state.base = null;
    return;
  }
  for (const side of ["plant", "controller"]) {
    const r = await fetch(`api/run/${encodeURIComponent(name)}/${side}.csv`);
    const csv = r.ok ? parseCsv(await r.text()) : {columns: [], rows: []};
    state.columns[side] = csv.columns;
    state.rows[side] = csv.rows;
    state.counts[side] = csv.rows.length;
  }
  addLawChart();
  addSignalCharts();
  state.base = null;
  for (const side of ["plant", "controller"]) {
    if (state.rows[side].length) {
      const t = timeOf(side, state.rows[side][0]);
      state.base = state.base === null ? t : Math.min(state.base, t);
    }
  }
  redraw();
}

async function listRuns(select) {
  const r = await fetch("api/runs");
  if (!r.ok) return;
  const {runs} = await r.json();
  const sel = document.getElementById("run");
  for (const n of runs) {
    const o = document.createElement("option");
    o.value = n;
    o.textContent = n;
    sel.appendChild(o);
  }
  if (select) {
    sel.value = select;
    showRun(select);
  }
}

build();
document.getElementById("pause").onclick = e => {
  state.paused = !state.paused;
  e.target.textContent = state.paused ? "resume" : "pause";
  if (!state.paused) schedule();
};
document.getElementById("autoscale").onclick = () => {
  for (const g of Object.values(charts)) g.updateOptions({dateWindow: null, valueRange: null});
};
document.getElementById("window").onchange = e => { state.windowS = Number(e.target.value); schedule(); };
document.getElementById("run").onchange = e => showRun(e.target.value);
listRuns(new URLSearchParams(location.search).get("run"));
connect();
