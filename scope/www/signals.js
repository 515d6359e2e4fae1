// The scope page's charts of a run's own signals (a module of app.js's): the law's own signals
// (the controller's law_* columns) in one chart, and the signal table's signals, listed from
// the controller's columns, each charted when chosen. `page` is app.js's: its state, charts,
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

  function addSignalCharts() {
    const signals = tableSignals();
    const box = document.getElementById("signals");
    const key = signals.map(s => s.column).join(",");
    if (!signals.length || box.dataset.key === key) return;
    box.dataset.key = key;
    box.replaceChildren();
    // The load pressure's chart only where the table has a load pressure.
    if (page.panels.pressure) page.panels.pressure.hidden = !signals.some(s => s.name === "load_pressure");
    const legend = document.createElement("b");
    legend.textContent = `signal table (${signals.length}): `;
    box.appendChild(legend);
    for (const s of signals) {
      const l = document.createElement("label");
      l.innerHTML = `<input type="checkbox"> ${s.name} <small>(${s.kind})</small>`;
      const input = l.querySelector("input");
      input.dataset.signal = s.name;
      input.onchange = e => showSignal(s, e.target.checked);
      box.appendChild(l);
      if (!s.paper) {
        input.checked = true;
        showSignal(s, true);
      }
    }
  }

  function showSignal(s, on) {
    const id = `signal-${s.name}`;
    if (on && !page.charts[id]) {
      const c = {id, title: `${s.kind} ${s.name} (controller's ${s.column})`,
                 series: [[s.name, "controller", s.column, 1]]};
      page.CHARTS.push(c);
      page.buildChart(c);
    }
    if (page.panels[id]) page.panels[id].hidden = !on;
    page.schedule();
  }

  return {addLawChart, addSignalCharts};
}
