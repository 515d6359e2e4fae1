// The scope page's console, a module beside the charts' (app.js): live changes to the running
// rig (POST /api/change, one "key=value" each). Both processes validate a change like the
// configuration and apply it at a sample boundary; the answer says when, or why not. Beyond
// localhost a change needs the token the scope printed.
const consoleState = {values: null, laws: ""};

function message(text, ok) {
  const m = document.getElementById("console-msg");
  m.textContent = text;
  m.className = ok ? "ok" : "bad";
}

async function refreshLive() {
  const r = await fetch("api/live");
  if (!r.ok) return;
  const live = await r.json();
  document.getElementById("token-box").hidden = !live.token_required;
  const side = live.controller || live.plant;
  if (!side) {
    consoleState.values = null;
    message("no rig of this instance runs in real time: nothing to change", false);
    return;
  }
  const v = consoleState.values = side.values;
  // The changes this run has taken so far (its schedule's and the console's), in order.
  document.getElementById("console-log").textContent = side.changes.length
    ? `changes this run (${side.changes.length}): ${side.changes.join("; ")}` : "no changes this run yet";
  // A field being edited keeps what is typed in it.
  const put = (id, key) => {
    const el = document.getElementById(id);
    if (el !== document.activeElement) el.value = v[key];
  };
  document.getElementById("ref-kind").value = v["controller.reference.kind"] === "constant" ? "constant" : "sine";
  put("ref-amplitude", "controller.reference.amplitude");
  put("ref-frequency", "controller.reference.frequency_hz");
  put("ref-offset", "controller.reference.offset");
  lawFields(side.laws || []);
  sensorChoices(side.sensors || []);
  for (const law of side.laws || []) {
    for (const key of law.keys) put(`${law.name}-${key.name}`, `controller.${law.name}.${key.name}`);
  }
  put("load-base", "load.base_n");
  put("load-amplitude", "load.amplitude_n");
  put("load-frequency", "load.frequency_hz");
  put("wire-noise", "wire.sensors.position.noise_lsb");
}

// One fieldset per law the run holds, with a field per live key, as the rig describes them
// (its laws' key tables): rebuilt only when the laws differ.
function lawFields(laws) {
  const shape = JSON.stringify(laws.map(l => [l.name, l.keys.map(k => k.name)]));
  if (shape === consoleState.laws) return;
  consoleState.laws = shape;
  const box = document.getElementById("law-keys");
  box.replaceChildren();
  for (const law of laws.filter(l => l.keys.length > 0)) {
    const set = document.createElement("fieldset");
    const legend = document.createElement("legend");
    legend.textContent = law.name;
    legend.title = law.summary;
    set.append(legend);
    for (const key of law.keys) {
      const label = document.createElement("label");
      const input = document.createElement("input");
      input.id = `${law.name}-${key.name}`;
      input.size = 6;
      input.title = `${key.help}; ${key.min} to ${key.max}`;
      label.append(`${key.name} `, input);
      set.append(label);
    }
    const button = document.createElement("button");
    button.id = `set-${law.name}`;
    button.textContent = "set";
    button.onclick = () => change(...changed(law.keys.map(k => [`controller.${law.name}.${k.name}`, `${law.name}-${k.name}`])));
    set.append(button);
    box.append(set);
  }
}

// The fault row's sensors: the signal table's, in wire order.
function sensorChoices(sensors) {
  const select = document.getElementById("fault-sensor");
  if (select.options.length === sensors.length &&
      sensors.every((name, i) => select.options[i].value === name)) return;
  select.replaceChildren(...sensors.map(name => new Option(name, name)));
}

// Sends the changes in order; stops at the first rejected one. Returns true if all applied.
// The fields take the rig's new values before the answer shows, so that what is typed after
// it is not overwritten by a refresh still on its way.
async function change(...sets) {
  if (sets.length === 0) {
    message("nothing to change: the fields hold the rig's values", false);
    return true;
  }
  const answers = [];
  for (const set of sets) {
    const r = await fetch("api/change", {
      method: "POST", body: set,
      headers: {"Content-Type": "text/plain", "X-Scope-Token": document.getElementById("token").value || "local"},
    });
    let a;
    try { a = await r.json(); } catch (e) { a = {ok: false, answer: {error: `HTTP ${r.status}`}}; }
    if (!a.ok) {
      // Refused by one process after the other had applied it: the relay undid it there.
      const undone = a.undone ? Object.keys(a.undone) : [];
      const why = `${a.role ? a.role + ": " : ""}${a.answer ? a.answer.error : "?"}`;
      message(`rejected, nothing changed: ${set}: ${why}` +
              (undone.length ? ` (undone at ${undone.join(", ")})` : ""), false);
      return false;
    }
    const at = Object.entries(a.sides).map(([side, s]) =>
      `${side} at t = ${s.applied_s === null ? "(queued)" : s.applied_s.toFixed(3) + " s"}`).join(", ");
    answers.push(`applied ${set}: ${at}`);
  }
  await refreshLive();
  message(answers.join("; "), true);
  return true;
}

// The value of an input as a TOML number; the page sends what was typed (the rig validates).
const field = id => document.getElementById(id).value.trim();
// Only the fields that differ from the rig's values become changes.
function changed(pairs) {
  const v = consoleState.values || {};
  return pairs.filter(([key, id]) => String(v[key]) !== field(id)).map(([key, id]) => `${key}=${field(id)}`);
}

document.getElementById("set-reference").onclick = () => {
  const kind = field("ref-kind");
  const table = kind === "constant" ? `{kind="constant", offset=${field("ref-offset")}}`
    : `{kind="sine", amplitude=${field("ref-amplitude")}, frequency_hz=${field("ref-frequency")}, offset=${field("ref-offset")}}`;
  change(`controller.reference=${table}`);
};
document.getElementById("set-load").onclick = () =>
  change(...changed([["load.base_n", "load-base"], ["load.amplitude_n", "load-amplitude"], ["load.frequency_hz", "load-frequency"]]));
document.getElementById("set-noise").onclick = () => change(`wire.noise_lsb=${field("wire-noise")}`);
document.getElementById("set-fault").onclick = () => {
  const faults = {none: "{}", nan: "{nan_from_s=0.0}", freeze: "{freeze_from_s=0.0}",
                  spike: "{spike_probability=0.01, spike_lsb=2000.0}"};
  change(`wire.sensors.${field("fault-sensor")}.faults=${faults[field("fault-kind")]}`);
};
document.getElementById("set-free").onclick = () => change(field("free-set"));
refreshLive();
setInterval(() => { if (!consoleState.values) refreshLive(); }, 2000);
