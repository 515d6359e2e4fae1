// The scope page's charts of a run's own signals (a module of app.js's): the law's own signals
// (the controller's law_* columns) in one chart, and the signal table's signals, listed from
// the controller's columns, each charted when chosen; a multi-axis rig's per axis (its legs'
// position_<leg>, load_pressure_<leg>, spool_<leg>, valve_current_<leg> in one chart each)
// and its pose. `page` is app.js's: its state, charts,
// panels and chart list, how it builds a chart and schedules a redraw, and names.json's
// sensor_columns.
export function signalCharts(page) {
  // A law of its own publishes signals, the controller's law_* columns: a chart of them.
  function addLawChart() {
    const names = page.state.columns.controller.filter(n => n.startsWith("law_"));
    if (page.charts.law || !names.length) return;
    const c = {id: "law", title: "the law's own signals", series: names.map(n => [n.slice(4), "controller", n, 1])};
    page.CHARTS.push(c);
    page.buildChart(c);
  }

  // The signal table's signals, from the controller's columns (docs/telemetry.md): the paper's
  // sensors where the table has them (a column of NaN where it has not), sensor_<name>, the valve
  // current u_ma and command_<name>. A box per signal; a chart of each one chosen, the table's
  // signals beyond the paper's chosen at first.
  function tableSignals() {
    const cols = page.state.columns.controller, rows = page.state.rows.controller;
    const last = rows.length ? rows[rows.length - 1] : null;
    const has = c => cols.includes(c) && (!last || last[cols.indexOf(c)] !== null);
    const out = [];
    for (const [name, column] of Object.entries(page.sensorColumns)) {
      if (has(column)) out.push({name, column, kind: "sensor", paper: true});
    }
    // (sensor_seq and sensor_age_us are the record's own: no signal takes those names)
    const own = ["sensor_seq", "sensor_age_us"];
    for (const c of cols.filter(c => c.startsWith("sensor_") && !own.includes(c))) {
      out.push({name: c.slice(7), column: c, kind: "sensor"});
    }
    if (has("u_ma")) out.push({name: "valve_current", column: "u_ma", kind: "command", paper: true});
    for (const c of cols.filter(c => c.startsWith("command_"))) out.push({name: c.slice(8), column: c, kind: "command"});
    return out;
  }

  // A multi-axis rig's legs: the table's position_<leg> sensors.
  const LEG = ["position", "velocity", "load_pressure", "spool", "valve_current"];
  function legsOf(signals) {
    return signals.filter(s => s.kind === "sensor" && s.name.startsWith("position_") && s.name.length > 9)
      .map(s => s.name.slice(9));
  }
  function legOf(name, legs) {
    return legs.find(l => LEG.some(p => name === `${p}_${l}`));
  }

  // One chart per axis: its length (measured, true, the law's reference), load pressure, spool
  // and valve current, each in a unit that puts them on one scale; and the body's pose.
  function axisChart(leg, index) {
    const cols = page.state.columns;
    const series = [
      [`length, measured (mm)`, "controller", `sensor_position_${leg}`, 1e3],
      [`length, true (mm)`, "plant", `position_${leg}`, 1e3],
      [`reference (mm)`, "controller", `law_ref_leg${index + 1}`, 1e3],
      [`load pressure (MPa)`, "controller", `sensor_load_pressure_${leg}`, 1e-6],
      [`spool (um)`, "controller", `sensor_spool_${leg}`, 1e6],
      [`valve current (mA)`, "controller", `command_valve_current_${leg}`, 1],
    ].filter(([, side, column]) => cols[side].includes(column));
    return {id: `axis-${leg}`, title: `axis ${leg}`, series};
  }
  function poseChart() {
    const cols = page.state.columns.plant;
    const series = [["x (mm)", "pose_x", 1e3], ["y (mm)", "pose_y", 1e3], ["z (mm)", "pose_z", 1e3],
                    ["roll (mrad)", "pose_roll", 1e3], ["pitch (mrad)", "pose_pitch", 1e3],
                    ["yaw (mrad)", "pose_yaw", 1e3]]
      .filter(([, column]) => cols.includes(column)).map(([label, column, k]) => [label, "plant", column, k]);
    return series.length ? {id: "pose", title: "the body's pose (plant, true)", series} : null;
  }
  function showChart(c, on) {
    if (on && !page.charts[c.id]) {
      page.CHARTS.push(c);
      page.buildChart(c);
    }
    if (page.panels[c.id]) page.panels[c.id].hidden = !on;
    page.schedule();
  }
  function addBox(box, text, kind, on, toggle) {
    const l = document.createElement("label");
    l.innerHTML = `<input type="checkbox"> ${text} <small>(${kind})</small>`;
    const input = l.querySelector("input");
    input.dataset.signal = text;
    input.onchange = e => toggle(e.target.checked);
    box.appendChild(l);
    if (on) {
      input.checked = true;
      toggle(true);
    }
  }

  function addSignalCharts() {
    const signals = tableSignals();
    const box = document.getElementById("signals");
    const key = signals.map(s => s.column).join(",");
    if (!signals.length || box.dataset.key === key) return;
    box.dataset.key = key;
    box.replaceChildren();
    // The load pressure's chart only where the table has a load pressure.
    if (page.panels.pressure) page.panels.pressure.hidden = !signals.some(s => s.name === "load_pressure");
    if (page.panels.current) page.panels.current.hidden = !signals.some(s => s.name === "valve_current");
    const legend = document.createElement("b");
    legend.textContent = `signal table (${signals.length}): `;
    box.appendChild(legend);
    const legs = legsOf(signals);
    legs.forEach((leg, i) => { const c = axisChart(leg, i); addBox(box, c.title, "axis", true, on => showChart(c, on)); });
    const pose = poseChart();
    if (pose) addBox(box, "pose", "body", true, on => showChart(pose, on));
    for (const s of signals.filter(s => !legOf(s.name, legs))) {
      addBox(box, s.name, s.kind, !s.paper, on => showSignal(s, on));
    }
  }

  function showSignal(s, on) {
    const id = `signal-${s.name}`;
    showChart(page.charts[id] ? {id} : {id, title: `${s.kind} ${s.name} (controller's ${s.column})`,
                                        series: [[s.name, "controller", s.column, 1]]}, on);
  }

  return {addLawChart, addSignalCharts};
}
