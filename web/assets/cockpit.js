// flightloop cockpit page: primary flight display from the sim's State, and pilot input to the sim.
// Messages arrive from /ws as {"topic": "state"|"loop"|"events"|"autopilot"|"cueing"|"error"|"reply"|"mapping"|
// "pilot", "msg": ...}; bus messages are SI (m, m/s, rad, Pa; NED / body FRD) and converted to display units
// here, once, and the autopilot targets typed in display units are converted back to SI here, once.
// The page sends the devices' raw axes; the cockpit server applies the input mapping (dead zone, expo,
// trim) and publishes the PilotInput, which it echoes back as "pilot".
"use strict";

const KT_PER_MPS = 3600 / 1852;
const FT_PER_M = 1 / 0.3048;
const DEG = 180 / Math.PI;
const G0 = 9.80665;
const INPUT_HZ = 50;        // pilot input frames per second sent to the sim
const KEY_RATE = 1.5;       // keyboard axis travel while a key is held, full deflections per second
const KEY_RETURN = 3.0;     // travel back to centre after release, per second
const THROTTLE_RATE = 0.3;  // throttle travel while a throttle key or trigger is held, per second

const el = (id) => document.getElementById(id);
const fmt = (x, digits) => (Number.isFinite(x) ? x.toFixed(digits) : "–");
const clamp = (x, lo, hi) => Math.min(hi, Math.max(lo, x));

let state = null;
let loop = null;
let socket = null;
let lastStateWall = 0;
let drawn = [];
// The display is redrawn when something it shows has arrived (the server pushes at 30 Hz), not on every
// animation frame: drawing unchanged frames at 60 Hz took the CPU that the 50 Hz input timer needs on a
// loaded machine without a GPU.
let displayDirty = true;

// ---- connection ---------------------------------------------------------------------------

function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onmessage = (event) => {
    const frame = JSON.parse(event.data);
    displayDirty = true;
    if (frame.topic === "state") {
      state = frame.msg; lastStateWall = performance.now();
      onAircraft(state.aircraft);
      onStateForPlot(state);
      timelineEnd = Math.max(timelineEnd, state.t_ns / 1e9);
    }
    else if (frame.topic === "loop") { loop = frame.msg; }
    else if (frame.topic === "events") {
      el("last_event").textContent = `${frame.msg.kind}${frame.msg.text ? ": " + frame.msg.text : ""} (t ${fmt(frame.msg.t_ns / 1e9, 2)} s)`;
    }
    else if (frame.topic === "error") { el("error").textContent = frame.msg; }
    else if (frame.topic === "reply") { onReply(frame.msg); }
    else if (frame.topic === "mapping") { onMapping(frame.msg); }
    else if (frame.topic === "pilot") { onPilotSent(frame.msg); }
    else if (frame.topic === "autopilot") { onAutopilot(frame.msg); }
    else if (frame.topic === "cueing") { el("cueing_now").textContent = frame.msg.algorithm; }
  };
  socket.onclose = () => { setStatus("down", "disconnected from the viewer; retrying…"); setTimeout(connect, 1000); };
}

function setStatus(kind, text) {
  const status = el("status");
  status.className = kind;
  status.textContent = text;
}

// ?view=off leaves the 3D view out (a slow machine without a GPU renders it in software, which takes
// CPU from this page; the frame runs in a renderer process of its own, see web/cockpit.py).
const showView = new URLSearchParams(location.search).get("view") !== "off";
fetch("/config.json").then((r) => r.json()).then((config) => {
  if (showView) el("view").src = config.view_url;
  else el("view").remove();
  document.title = `flightloop cockpit · ${config.run}`;
  window.flightloopRun = config.run;
});
connect();

// ---- run control --------------------------------------------------------------------------
// Commands go to the viewer's server as {"command", "request", "id"}; it asks the run's node on the
// bus and answers {"topic": "reply", "msg": {"id", "command", "ok", "error", "t_s", "paused", ...}}.
// A status poll once a second tells a live sim (no "finished" field) from a replay.

let commandId = 0;
let statusPending = false;
let node = null;          // null: nobody answered yet; "sim" or "replay"
let nodePaused = false;
let timelineEnd = 0;      // the timeline's end, s: the replay's end_s, else the latest run time seen
let scrubbing = false;

function sendCommand(command, request = null) {
  if (!socket || socket.readyState !== WebSocket.OPEN) { showReply({ command, ok: false, error: "not connected" }); return; }
  commandId += 1;
  socket.send(JSON.stringify({ command, request, id: commandId }));
  if (command !== "status") {
    el("command_reply").className = "";
    el("command_reply").textContent = `${command}: sent, waiting for the answer…`;
  }
  return commandId;
}
window.flightloopCommand = sendCommand;

function showReply(reply) {
  const out = el("command_reply");
  out.className = reply.ok ? "" : "failed";
  const extra = [
    reply.t_s !== undefined ? `t ${fmt(reply.t_s, 2)} s` : null,
    reply.paused ? "paused" : null,
    reply.speed ? `×${reply.speed}` : null,
    reply.algorithm ? `cueing ${reply.algorithm}` : null,
    reply.turbulence ? `turbulence ${reply.turbulence}` : null,
    reply.autopilot ? `autopilot ${reply.autopilot.engaged.join(", ") || "off"}` : null,
    reply.loaded ? `flying ${reply.loaded}` : null,
  ].filter((x) => x !== null);
  out.textContent = reply.ok
    ? `${reply.command}: ok${extra.length ? " · " + extra.join(" · ") : ""}`
    : `${reply.command || "command"} failed: ${reply.error}`;
  if (reply.ok && reply.algorithm) el("cueing_now").textContent = reply.algorithm;
  if (reply.ok && reply.turbulence) el("turbulence_now").textContent = reply.turbulence;
  if (reply.ok && reply.autopilot) onAutopilot(reply.autopilot);
  if (reply.ok && reply.loaded) el("loaded_now").textContent = reply.loaded;
}

function onReply(reply) {
  if (reply.command === "status") {
    statusPending = false;
    if (!reply.ok) { node = null; el("run_node").textContent = "none answering"; return; }
  } else {
    showReply(reply);
  }
  if (!reply.ok) return;
  if (reply.finished !== undefined || reply.speed !== undefined) node = "replay";
  else if (reply.command === "status" || node === null) node = node || "sim";
  if (reply.paused !== undefined) nodePaused = reply.paused;
  if (reply.end_s !== undefined) timelineEnd = reply.end_s;
  if (reply.t_s !== undefined) {
    timelineEnd = Math.max(timelineEnd, reply.t_s);
    el("run_t").textContent = `${fmt(reply.t_s, 2)} s`;
  }
  el("run_node").textContent = node + (nodePaused ? " (paused)" : "") + (reply.finished ? " (finished)" : "");
  el("replay").className = node === "replay" ? "shown" : "";
  el("replay_play").textContent = nodePaused ? "play" : "pause";
  if (reply.speed !== undefined) el("replay_speed").value = String(reply.speed);
  if (node === "replay" && !scrubbing && reply.t_s !== undefined) {
    el("timeline").max = String(Math.max(timelineEnd, 1));
    el("timeline").value = String(reply.t_s);
    el("timeline_t").textContent = `${fmt(reply.t_s, 2)} / ${fmt(timelineEnd, 2)} s`;
  }
}

setInterval(() => {
  if (statusPending || !socket || socket.readyState !== WebSocket.OPEN) return;
  statusPending = true;
  sendCommand("status");
}, 1000);

el("cmd_pause").onclick = () => sendCommand("pause");
el("cmd_resume").onclick = () => sendCommand("resume");
el("cmd_reset").onclick = () => sendCommand("reset");
el("replay_play").onclick = () => sendCommand(nodePaused ? "resume" : "pause");
el("replay_speed").onchange = () => sendCommand("speed", { speed: Number(el("replay_speed").value) });
el("timeline").oninput = () => { scrubbing = true; el("timeline_t").textContent = `${fmt(Number(el("timeline").value), 2)} s`; };
el("timeline").onchange = () => { scrubbing = false; sendCommand("seek", { t_s: Number(el("timeline").value) }); };

// ---- pilot input --------------------------------------------------------------------------
// The page reads the devices and sends their raw axes; dead zone, expo and trim are the cockpit server's
// (one mapping, pilot_models.input_mapping). Trim buttons and the settings go to the server as frames.

const keys = new Set();
const axes = { pitch: 0, roll: 0, pedal: 0 };
const AXIS_KEYS = ["ArrowUp", "ArrowDown", "ArrowLeft", "ArrowRight", "PageUp", "PageDown", "KeyZ", "KeyX", "KeyB"];
const TRIM_REPEAT_MS = 250; // a held trim button trims again this often
let throttle = null;  // null: the sim keeps its trim throttle until the pilot moves the throttle
let inputSeq = 0;
let inputSource = "none";
const sendTimes = [];

function sendFrame(frame) {
  if (socket && socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(frame));
}

function trim(direction, source) {  // +1: nose up
  if (inputSource === "none") inputSource = source;
  sendFrame({ trim: { axis: "pitch", direction } });
}

function disconnectAutopilot() {
  sendCommand("autopilot", { disengage: ["all"] });
}

const typing = (event) => ["INPUT", "SELECT", "TEXTAREA"].includes(event.target.tagName);
window.addEventListener("keydown", (event) => {
  if (typing(event)) return;
  if (AXIS_KEYS.includes(event.code)) {
    keys.add(event.code);
    event.preventDefault();
  } else if (event.code === "Home" || event.code === "End") {
    trim(event.code === "End" ? 1 : -1, "keyboard");  // the key's own repeat trims on while held
    event.preventDefault();
  } else if (event.code === "KeyD" && !event.repeat) {
    disconnectAutopilot();
  } else if ((event.code === "BracketLeft" || event.code === "BracketRight") && !event.repeat) {
    moveFlapLever(event.code === "BracketRight" ? 1 : -1);
  }
});
window.addEventListener("keyup", (event) => keys.delete(event.code));
window.addEventListener("blur", () => keys.clear());
el("trim_nose_up").onclick = () => trim(1, "keyboard");
el("trim_nose_down").onclick = () => trim(-1, "keyboard");
el("ap_disconnect").onclick = disconnectAutopilot;
el("flaps_up").onclick = () => moveFlapLever(-1);
el("flaps_down").onclick = () => moveFlapLever(1);

// ---- flap lever ---------------------------------------------------------------------------
// The lever moves a setting at a time between the aircraft's settings (/aircraft.json, for the aircraft
// the State names), from where the sim has the flaps when it was not moved yet; the sim moves the flaps
// to it at their own speed. An aircraft without flaps has no settings: the lever does nothing.

let flapSettings = [];     // deg, the aircraft's lever settings
let flapsAircraft = null;  // the aircraft those are for
let flapLever = null;      // deg; null: not moved on this page (the sim keeps its lever)

function onAircraft(key) {
  if (key === flapsAircraft) return;
  flapsAircraft = key;
  flapSettings = [];
  flapLever = null;
  fetch(`/aircraft.json?key=${encodeURIComponent(key)}`).then((r) => r.json()).then((info) => {
    if (flapsAircraft === key) flapSettings = info.flap_settings_deg || [];
  }).catch(() => {});
}

function appliedFlapsDeg() {
  return state && state.controls.flap_rad !== null && state.controls.flap_rad !== undefined
    ? state.controls.flap_rad * DEG : null;
}

function moveFlapLever(direction) {
  if (!flapSettings.length) return;
  const from = flapLever !== null ? flapLever : (appliedFlapsDeg() ?? 0);
  const next = direction > 0 ? flapSettings.find((d) => d > from + 1e-6)
    : [...flapSettings].reverse().find((d) => d < from - 1e-6);
  if (next === undefined) return;
  flapLever = next;
  if (inputSource === "none") inputSource = "keyboard";  // a lever moved: the page flies from now on
}

function keyAxis(negative, positive, current, dt) {
  const target = (keys.has(positive) ? 1 : 0) - (keys.has(negative) ? 1 : 0);
  const rate = target === 0 ? KEY_RETURN : KEY_RATE;
  const step = rate * dt;
  return Math.abs(target - current) <= step ? target : current + Math.sign(target - current) * step;
}

function gamepad() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const pad of pads) if (pad && pad.connected) return pad;
  return null;
}

function buttonValue(pad, index) {
  const button = pad.buttons[index];
  return button ? (typeof button === "object" ? button.value : button) : 0;
}

// Gamepad buttons (standard mapping): d-pad up (12) trims nose down, d-pad down (13) nose up, B (1)
// disconnects the autopilot; a press acts at once, a held trim button repeats.
const padHeld = {};
function padButtons(pad, now) {
  for (const [index, action] of [[12, () => trim(-1, "gamepad")], [13, () => trim(1, "gamepad")], [1, disconnectAutopilot]]) {
    const down = buttonValue(pad, index) > 0.5;
    const since = padHeld[index];
    if (down && (since === undefined || (index !== 1 && now - since >= TRIM_REPEAT_MS))) {
      padHeld[index] = now;
      action();
    } else if (!down) delete padHeld[index];
  }
}

function appliedThrottle() {
  return state ? state.controls.throttle : 0;
}

function readInputs(dt, now) {
  axes.pitch = keyAxis("ArrowUp", "ArrowDown", axes.pitch, dt);
  axes.roll = keyAxis("ArrowLeft", "ArrowRight", axes.roll, dt);
  axes.pedal = keyAxis("KeyZ", "KeyX", axes.pedal, dt);
  let throttleDelta = ((keys.has("PageUp") ? 1 : 0) - (keys.has("PageDown") ? 1 : 0)) * THROTTLE_RATE * dt;
  let pitch = axes.pitch, roll = axes.roll, pedal = axes.pedal;
  let brake = keys.has("KeyB") ? 1 : 0;  // wheel brakes while B (or the left shoulder button) is held
  // Silent until the pilot first touches a control; from then on the page flies the aircraft.
  let source = keys.size || inputSource !== "none" ? "keyboard" : "none";
  const pad = gamepad();
  if (pad) {
    // Standard mapping: left stick x/y (pulling back is +y: nose up), right stick x, triggers throttle.
    roll += pad.axes[0] || 0;
    pitch += pad.axes[1] || 0;
    pedal += pad.axes[2] || 0;
    throttleDelta += (buttonValue(pad, 7) - buttonValue(pad, 6)) * THROTTLE_RATE * dt;
    brake = Math.max(brake, buttonValue(pad, 4));
    padButtons(pad, now);
    source = "gamepad";
  }
  if (throttleDelta !== 0) throttle = clamp((throttle === null ? appliedThrottle() : throttle) + throttleDelta, 0, 1);
  return { pitch: clamp(pitch, -1, 1), roll: clamp(roll, -1, 1), pedal: clamp(pedal, -1, 1), brake, source };
}

// Polled at twice the send rate and sent when a period is due, so timer jitter costs no frames.
let lastInputWall = performance.now();
let nextSendWall = lastInputWall;
setInterval(() => {
  const now = performance.now();
  if (now < nextSendWall) return;
  nextSendWall = Math.max(nextSendWall + 1000 / INPUT_HZ, now - 1000 / INPUT_HZ);
  const input = readInputs((now - lastInputWall) / 1000, now);
  lastInputWall = now;
  if (input.source !== "none") inputSource = input.source;
  if (!socket || socket.readyState !== WebSocket.OPEN || inputSource === "none") return;
  sendFrame({
    raw: {
      t_ns: Math.round((performance.timeOrigin + now) * 1e6),
      seq: inputSeq++,
      pitch: input.pitch,
      roll: input.roll,
      pedal: input.pedal,
      throttle: throttle,
      brake: input.brake,
      flaps_deg: flapLever,
      source: `browser-${inputSource}`,
    },
  });
  sendTimes.push(now);
  while (sendTimes.length && now - sendTimes[0] > 1000) sendTimes.shift();
  el("input_source").textContent = inputSource;
  el("inputs_sent").textContent = inputSeq;
  el("input_rate_hz").textContent = `${sendTimes.length} Hz`;
  el("raw_pitch").textContent = fmt(input.pitch, 2);
  el("raw_roll").textContent = fmt(input.roll, 2);
  el("raw_pedal").textContent = fmt(input.pedal, 2);
  el("raw_throttle").textContent = throttle === null ? "trim" : fmt(throttle, 2);
  el("raw_brake").textContent = fmt(input.brake, 2);
  el("raw_flaps").textContent = flapLever === null ? "–" : `${fmt(flapLever, 0)}°`;
}, 500 / INPUT_HZ);

function onPilotSent(input) {  // the PilotInput the cockpit server published: what the sim is sent
  el("sent_pitch").textContent = fmt(input.stick_pitch, 3);
  el("sent_roll").textContent = fmt(input.stick_roll, 3);
  el("sent_pedal").textContent = fmt(input.pedal, 3);
  el("sent_throttle").textContent = input.throttle === null ? "trim" : fmt(input.throttle, 2);
  el("sent_brake").textContent = fmt(input.brake, 2);
  el("sent_flaps").textContent = input.flaps_deg === null || input.flaps_deg === undefined ? "–" : `${fmt(input.flaps_deg, 0)}°`;
}

const MAPPED_AXES = ["pitch", "roll", "pedal"];
function onMapping(mapping) {  // the server's mapping (it changed, or this page just connected)
  window.flightloopMapping = mapping;
  for (const axis of MAPPED_AXES) {
    for (const field of ["dead_zone", "expo"]) {
      const input = el(`${field}_${axis}`);
      if (document.activeElement !== input) input.value = String(mapping[axis][field]);
    }
    el(`trim_${axis}`).textContent = fmt(mapping[axis].trim, 2);
  }
}
for (const axis of MAPPED_AXES) {
  for (const field of ["dead_zone", "expo"]) {
    el(`${field}_${axis}`).onchange = (event) => {
      el("error").textContent = "";
      sendFrame({ mapping: { axis, [field]: Number(event.target.value) } });
    };
  }
}

// ---- autopilot, cueing, turbulence --------------------------------------------------------
// Targets typed in display units, sent in SI (AutopilotRequest); the engaged modes and targets come
// from the autopilot topic (AutopilotStatus) and the command's reply. Mode names are the law's; a
// refused request's reply names the modes it knows. The suggestions are the "flightloop" law's
// (simulator/autopilot/flightloop_law.py); any name can be typed. A mode with no target typed engages
// holding the present value.

const AP_TARGETS = [
  // row id, target name (SI), display unit -> SI, suggested mode
  { id: "altitude", target: "altitude_m", toSI: (ft) => ft / FT_PER_M, mode: "altitude_hold" },
  { id: "heading", target: "heading_rad", toSI: (deg) => (((deg % 360) + 360) % 360) / DEG, mode: "heading_hold" },
  { id: "airspeed", target: "cas_mps", toSI: (kt) => kt / KT_PER_MPS, mode: "cas_hold" },
  { id: "vertical_speed", target: "vertical_speed_mps", toSI: (fpm) => fpm / FT_PER_M / 60, mode: "vertical_speed" },
];
const TARGET_DISPLAY = {  // SI target -> [label, SI -> display, digits, unit]
  altitude_m: ["ALT", (m) => m * FT_PER_M, 0, "ft"],
  heading_rad: ["HDG", (r) => ((r * DEG) % 360 + 360) % 360, 0, "°"],
  cas_mps: ["CAS", (v) => v * KT_PER_MPS, 0, "kt"],
  vertical_speed_mps: ["VS", (v) => v * FT_PER_M * 60, 0, "fpm"],
  bank_rad: ["BANK", (r) => r * DEG, 1, "°"],
  pitch_rad: ["PITCH", (r) => r * DEG, 1, "°"],
  bank_limit_rad: ["BANK LIM", (r) => r * DEG, 0, "°"],
  course_rad: ["CRS", (r) => ((r * DEG) % 360 + 360) % 360, 0, "°"],
};
const SUGGESTED_MODES = ["altitude_hold", "heading_hold", "cas_hold", "vertical_speed", "pitch_hold", "roll_hold",
  "course", "localiser", "glide_slope", "pitch_damper", "roll_damper", "yaw_damper", "turn_coordination"];
let autopilot = null;  // the latest AutopilotStatus
window.flightloopAutopilot = () => autopilot;

function targetText(name, value) {
  const shown = TARGET_DISPLAY[name];
  return shown ? `${shown[0]} ${fmt(shown[1](value), shown[2])} ${shown[3]}` : `${name} ${fmt(value, 3)}`;
}

function onAutopilot(status) {
  autopilot = status;
  el("ap_engaged").textContent = status.engaged.length ? status.engaged.join(", ") : "none";
  el("ap_law").textContent = status.law + (status.reason ? ` (${status.reason})` : "");
  el("ap_buttons").replaceChildren(...status.engaged.map((mode) => {
    const button = document.createElement("button");
    button.textContent = `× ${mode}`;
    button.title = `disengage ${mode}`;
    button.onclick = () => sendCommand("autopilot", { disengage: [mode] });
    return button;
  }));
  const known = new Set([...SUGGESTED_MODES, ...status.engaged]);
  el("ap_modes").replaceChildren(...[...known].map((m) => new Option(m, m)));
}

el("ap_modes").replaceChildren(...SUGGESTED_MODES.map((m) => new Option(m, m)));
for (const row of AP_TARGETS) {
  el(`ap_${row.id}_mode`).value = row.mode;
  el(`ap_${row.id}_set`).onclick = () => {
    const typed = el(`ap_${row.id}`).value.trim();
    const value = Number(typed);
    const mode = el(`ap_${row.id}_mode`).value.trim();
    if ((typed === "" && !mode) || (typed !== "" && !Number.isFinite(value))) {
      showReply({ command: "autopilot", ok: false, error: `type a ${row.id.replace("_", " ")} target or a mode` });
      return;
    }
    const targets = typed === "" ? {} : { [row.target]: row.toSI(value) };
    sendCommand("autopilot", { engage: mode ? [mode] : [], targets });
  };
}
el("cueing_set").onclick = () => sendCommand("cueing", { algorithm: el("cueing_algorithm").value });
el("turbulence_set").onclick = () => sendCommand("turbulence", { severity: el("turbulence_severity").value });
// The cockpit server waits longer for a load: the sim designs the new aircraft's autopilot first.
el("load_aircraft_go").onclick = () => sendCommand("load", { aircraft: el("load_aircraft").value.trim() });
el("load_scenario_go").onclick = () => sendCommand("load", { scenario: el("load_scenario").value.trim() });

// ---- live plot ----------------------------------------------------------------------------
// Any numeric field of the State, chosen from a list made from the State itself (vectors give one
// entry per component, nested messages their dotted names), over the last PLOT_SPAN_S of sim time.

const PLOT_SPAN_S = 20;
const plot = { field: null, points: [] };  // points: [t_s, value]
window.flightloopPlot = plot;

function numericFields(message, prefix = "", out = {}) {
  for (const [name, value] of Object.entries(message)) {
    if (typeof value === "number") out[prefix + name] = value;
    else if (Array.isArray(value)) value.forEach((v, i) => { if (typeof v === "number") out[`${prefix}${name}[${i}]`] = v; });
    else if (value && typeof value === "object") numericFields(value, `${prefix}${name}.`, out);
  }
  return out;
}

function onStateForPlot(s) {
  const fields = numericFields(s);
  const select = el("plot_field");
  const names = Object.keys(fields).filter((n) => n !== "t_ns" && n !== "seq");
  if (select.options.length !== names.length) {
    select.replaceChildren(...names.map((n) => new Option(n, n)));
    select.value = plot.field && names.includes(plot.field) ? plot.field : "h_msl_m";
    plot.field = select.value;
  }
  const t = s.t_ns / 1e9;
  if (plot.points.length && t < plot.points[plot.points.length - 1][0]) plot.points = [];  // restart or seek
  plot.points.push([t, fields[plot.field]]);
  while (plot.points.length && t - plot.points[0][0] > PLOT_SPAN_S) plot.points.shift();
}

el("plot_field").onchange = () => { plot.field = el("plot_field").value; plot.points = []; };

function drawPlot() {
  const c = el("plot"), g = c.getContext("2d"), w = c.width, h = c.height, pad = 6;
  g.fillStyle = "#000"; g.fillRect(0, 0, w, h);
  const pts = plot.points;
  if (pts.length < 2) return;
  let lo = Infinity, hi = -Infinity;
  for (const [, v] of pts) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
  const t1 = pts[pts.length - 1][0], t0 = t1 - PLOT_SPAN_S;
  const x = (t) => pad + ((t - t0) / PLOT_SPAN_S) * (w - 2 * pad);
  const y = (v) => h - pad - ((v - lo) / (hi - lo)) * (h - 2 * pad);
  g.strokeStyle = "#2a313a"; g.lineWidth = 1;
  for (let k = 0; k <= 4; k++) { g.beginPath(); g.moveTo(pad, pad + k * (h - 2 * pad) / 4); g.lineTo(w - pad, pad + k * (h - 2 * pad) / 4); g.stroke(); }
  g.strokeStyle = "#6fdc8c"; g.lineWidth = 2; g.beginPath();
  pts.forEach(([t, v], i) => (i ? g.lineTo(x(t), y(v)) : g.moveTo(x(t), y(v))));
  g.stroke();
  el("plot_value").textContent = fmt(pts[pts.length - 1][1], 4);
  el("plot_range").textContent = `min ${fmt(lo, 4)} · max ${fmt(hi, 4)} · last ${PLOT_SPAN_S} s (SI units)`;
}

// ---- display ------------------------------------------------------------------------------

function derived(s) {
  const [phi, theta, psi] = s.euler_rad;
  return {
    eas_kt: s.eas_mps * KT_PER_MPS,
    cas_kt: s.cas_mps * KT_PER_MPS,
    tas_kt: s.tas_mps * KT_PER_MPS,
    alt_ft: s.h_msl_m * FT_PER_M,
    vs_fpm: -s.v_ned_mps[2] * FT_PER_M * 60,
    heading_deg: ((psi * DEG) % 360 + 360) % 360,
    roll_deg: phi * DEG,
    pitch_deg: theta * DEG,
    nz_g: -s.specific_force_body_mps2[2] / G0,
    alpha_deg: s.alpha_rad * DEG,
    beta_deg: s.beta_rad * DEG,
  };
}

function updateReadouts(s, d) {
  el("sim_time").textContent = `${fmt(s.t_ns / 1e9, 2)} s`;
  el("eas_kt").textContent = `${fmt(d.eas_kt, 1)} kt`;
  el("cas_kt").textContent = `${fmt(d.cas_kt, 1)} kt`;
  el("tas_kt").textContent = `${fmt(d.tas_kt, 1)} kt`;
  el("alt_ft").textContent = `${fmt(d.alt_ft, 0)} ft`;
  el("vs_fpm").textContent = `${fmt(d.vs_fpm, 0)} fpm`;
  el("heading_deg").textContent = `${fmt(d.heading_deg, 1)}°`;
  el("roll_deg").textContent = `${fmt(d.roll_deg, 1)}°`;
  el("pitch_deg").textContent = `${fmt(d.pitch_deg, 1)}°`;
  el("nz_g").textContent = `${fmt(d.nz_g, 2)} g`;
  el("alpha_deg").textContent = `${fmt(d.alpha_deg, 2)}°`;
  el("beta_deg").textContent = `${fmt(d.beta_deg, 2)}°`;
  el("mach").textContent = fmt(s.mach, 3);
  el("elevator_deg").textContent = `${fmt(s.controls.elevator_rad * DEG, 2)}°`;
  el("aileron_deg").textContent = `${fmt(s.controls.aileron_rad * DEG, 2)}°`;
  el("rudder_deg").textContent = `${fmt(s.controls.rudder_rad * DEG, 2)}°`;
  el("throttle").textContent = fmt(s.controls.throttle, 2);
  el("brake_applied").textContent = fmt(s.controls.brake, 2);
  const flaps = appliedFlapsDeg();
  el("flaps_applied").textContent = flaps === null ? "none" : `${fmt(flaps, 1)}°`;
  if (loop) {
    el("loop_rate").textContent = `${fmt(loop.rate_hz, 0)} Hz (${loop.mode})`;
    el("loop_step").textContent = `${fmt(loop.step_mean_us, 0)} / ${fmt(loop.step_max_us, 0)} µs`;
    el("loop_lateness").textContent = `${fmt(loop.lateness_mean_us, 0)} / ${fmt(loop.lateness_max_us, 0)} µs`;
    el("loop_overruns").textContent = `${loop.overruns} (total ${loop.overruns_total})`;
    el("loop_factor").textContent = fmt(loop.realtime_factor, 3);
  }
}

// The PFD: attitude indicator in the middle, speed tape left, altitude tape right, heading below,
// vertical speed at the right edge. Pitch scale: PX_PER_DEG pixels per degree.
const canvas = el("pfd");
const ctx = canvas.getContext("2d");
const W = canvas.width, H = canvas.height;
const CX = W / 2, CY = 175, ADI_R = 135, PX_PER_DEG = 5;

function drawAttitude(d) {
  ctx.save();
  ctx.beginPath();
  ctx.rect(CX - ADI_R, CY - ADI_R, 2 * ADI_R, 2 * ADI_R);
  ctx.clip();
  ctx.translate(CX, CY);
  ctx.rotate(-d.roll_deg / DEG);
  ctx.translate(0, d.pitch_deg * PX_PER_DEG);
  ctx.fillStyle = "#2f7fd6"; ctx.fillRect(-600, -1200, 1200, 1200);
  ctx.fillStyle = "#8a5a2b"; ctx.fillRect(-600, 0, 1200, 1200);
  ctx.strokeStyle = "#fff"; ctx.fillStyle = "#fff"; ctx.lineWidth = 2;
  ctx.beginPath(); ctx.moveTo(-600, 0); ctx.lineTo(600, 0); ctx.stroke();
  ctx.font = "12px system-ui"; ctx.textAlign = "left"; ctx.textBaseline = "middle";
  for (let p = -80; p <= 80; p += 5) {
    if (p === 0) continue;
    const y = -p * PX_PER_DEG, half = p % 10 === 0 ? 40 : 20;
    ctx.beginPath(); ctx.moveTo(-half, y); ctx.lineTo(half, y); ctx.stroke();
    if (p % 10 === 0) { ctx.fillText(String(p), half + 5, y); ctx.fillText(String(p), -half - 22, y); }
  }
  ctx.restore();
  // Aircraft symbol and roll pointer (fixed to the display).
  ctx.strokeStyle = "#ffd21f"; ctx.lineWidth = 4;
  ctx.beginPath(); ctx.moveTo(CX - 70, CY); ctx.lineTo(CX - 25, CY); ctx.lineTo(CX - 25, CY + 10); ctx.stroke();
  ctx.beginPath(); ctx.moveTo(CX + 70, CY); ctx.lineTo(CX + 25, CY); ctx.lineTo(CX + 25, CY + 10); ctx.stroke();
  ctx.fillStyle = "#ffd21f"; ctx.fillRect(CX - 3, CY - 3, 6, 6);
  ctx.save();
  ctx.translate(CX, CY); ctx.strokeStyle = "#fff"; ctx.lineWidth = 2;
  for (const mark of [-60, -45, -30, -20, -10, 0, 10, 20, 30, 45, 60]) {
    ctx.save(); ctx.rotate(mark / DEG);
    ctx.beginPath(); ctx.moveTo(0, -ADI_R + 2); ctx.lineTo(0, -ADI_R + (mark % 30 === 0 ? 16 : 9)); ctx.stroke();
    ctx.restore();
  }
  ctx.rotate(-d.roll_deg / DEG);
  ctx.fillStyle = "#fff";
  ctx.beginPath(); ctx.moveTo(0, -ADI_R + 18); ctx.lineTo(-7, -ADI_R + 30); ctx.lineTo(7, -ADI_R + 30); ctx.fill();
  ctx.restore();
}

function drawTape(x, width, value, step, labelEvery, unit, align, bug = null) {
  const top = CY - ADI_R, height = 2 * ADI_R, pxPerUnit = 40 / step;
  ctx.save();
  ctx.fillStyle = "#222a33"; ctx.fillRect(x, top, width, height);
  ctx.beginPath(); ctx.rect(x, top, width, height); ctx.clip();
  ctx.strokeStyle = "#fff"; ctx.fillStyle = "#fff"; ctx.lineWidth = 1.5; ctx.font = "13px system-ui";
  ctx.textBaseline = "middle"; ctx.textAlign = align;
  const first = Math.floor((value - height / 2 / pxPerUnit) / step) * step;
  for (let v = first; v <= value + height / 2 / pxPerUnit; v += step) {
    const y = CY - (v - value) * pxPerUnit;
    const tickX = align === "right" ? x + width : x;
    ctx.beginPath(); ctx.moveTo(tickX, y); ctx.lineTo(tickX + (align === "right" ? -10 : 10), y); ctx.stroke();
    if (Math.round(v / step) % labelEvery === 0) ctx.fillText(String(Math.round(v)), align === "right" ? x + width - 14 : x + 14, y);
  }
  if (bug !== null) {  // the autopilot's target: a magenta bug on the tape's inner edge (at the edge when off scale)
    const y = clamp(CY - (bug - value) * pxPerUnit, top + 6, top + height - 6);
    const edge = align === "right" ? x + width : x;
    const out = align === "right" ? -1 : 1;
    ctx.fillStyle = "#ff4fd8";
    ctx.beginPath(); ctx.moveTo(edge, y - 7); ctx.lineTo(edge + out * 9, y - 7); ctx.lineTo(edge + out * 9, y + 7);
    ctx.lineTo(edge, y + 7); ctx.lineTo(edge + out * 4, y); ctx.fill();
  }
  ctx.restore();
  ctx.fillStyle = "#000"; ctx.strokeStyle = "#ffd21f"; ctx.lineWidth = 2;
  ctx.fillRect(x, CY - 14, width, 28); ctx.strokeRect(x, CY - 14, width, 28);
  ctx.fillStyle = "#fff"; ctx.font = "bold 15px system-ui"; ctx.textAlign = "center";
  ctx.fillText(`${Math.round(value)}`, x + width / 2, CY);
  ctx.font = "11px system-ui"; ctx.fillStyle = "#8a96a6"; ctx.fillText(unit, x + width / 2, CY - ADI_R - 9);
}

function drawHeading(d) {
  const y = CY + ADI_R + 12, width = 2 * ADI_R, pxPerDeg = 4;
  ctx.save();
  ctx.fillStyle = "#222a33"; ctx.fillRect(CX - ADI_R, y, width, 34);
  ctx.beginPath(); ctx.rect(CX - ADI_R, y, width, 34); ctx.clip();
  ctx.strokeStyle = "#fff"; ctx.fillStyle = "#fff"; ctx.font = "12px system-ui"; ctx.textAlign = "center";
  for (let h = Math.floor(d.heading_deg / 5) * 5 - 40; h <= d.heading_deg + 40; h += 5) {
    const x = CX + (h - d.heading_deg) * pxPerDeg;
    ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(x, y + (h % 10 === 0 ? 10 : 5)); ctx.stroke();
    if (h % 30 === 0) ctx.fillText(String(((h % 360) + 360) % 360 / 10).padStart(2, "0"), x, y + 22);
  }
  const target = autopilot && autopilot.targets.heading_rad;
  if (target !== undefined && target !== null) {  // heading bug, at the edge when off scale
    const off = ((target * DEG - d.heading_deg + 540) % 360) - 180;
    const x = CX + clamp(off, -ADI_R / pxPerDeg + 2, ADI_R / pxPerDeg - 2) * pxPerDeg;
    ctx.fillStyle = "#ff4fd8"; ctx.fillRect(x - 6, y, 12, 7);
  }
  ctx.restore();
  ctx.fillStyle = "#ffd21f";
  ctx.beginPath(); ctx.moveTo(CX, y + 2); ctx.lineTo(CX - 6, y - 8); ctx.lineTo(CX + 6, y - 8); ctx.fill();
}

// Autopilot annunciator above the attitude indicator: engaged modes and their targets (display units).
function drawAnnunciator() {
  ctx.font = "bold 13px system-ui"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
  if (!autopilot || !autopilot.engaged.length) {
    ctx.fillStyle = "#8a96a6"; ctx.fillText(autopilot ? "AP off" : "", CX, 12);
    return;
  }
  const targets = Object.entries(autopilot.targets).map(([name, value]) => targetText(name, value));
  ctx.fillStyle = "#6fdc8c";
  ctx.fillText(`AP ${autopilot.engaged.join(" ").toUpperCase()}${targets.length ? "   " + targets.join("  ") : ""}`, CX, 12);
}

function drawVerticalSpeed(d) {
  const x = W - 36, scale = ADI_R / 2000;  // ±2000 fpm full scale
  ctx.fillStyle = "#222a33"; ctx.fillRect(x, CY - ADI_R, 30, 2 * ADI_R);
  ctx.strokeStyle = "#fff"; ctx.lineWidth = 1;
  for (const v of [-2000, -1000, -500, 0, 500, 1000, 2000]) {
    const y = CY - v * scale;
    ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(x + 8, y); ctx.stroke();
  }
  const y = CY - clamp(d.vs_fpm, -2000, 2000) * scale;
  ctx.strokeStyle = "#6fdc8c"; ctx.lineWidth = 3;
  ctx.beginPath(); ctx.moveTo(x + 30, CY); ctx.lineTo(x + 4, y); ctx.stroke();
  ctx.fillStyle = "#fff"; ctx.font = "11px system-ui"; ctx.textAlign = "center";
  ctx.fillText(`${Math.round(d.vs_fpm / 10) * 10}`, x + 15, CY + ADI_R + 12);
}

function drawFooter(s, d) {
  ctx.fillStyle = "#d8dee6"; ctx.font = "13px system-ui"; ctx.textAlign = "left"; ctx.textBaseline = "middle";
  ctx.fillText(`G ${fmt(d.nz_g, 2)}   α ${fmt(d.alpha_deg, 1)}°   β ${fmt(d.beta_deg, 1)}°   M ${fmt(s.mach, 3)}`,
               10, H - 14);
  ctx.textAlign = "right";
  ctx.fillText(`${s.aircraft}   t ${fmt(s.t_ns / 1e9, 1)} s`, W - 10, H - 14);
}

function draw() {
  const now = performance.now();
  if (state) {
    const age = (now - lastStateWall) / 1000;
    if (age > 1 && (nodePaused || (loop && loop.paused))) setStatus("stale", `paused · run ${window.flightloopRun || ""}`);
    else if (age > 1) setStatus("stale", `no data for ${age.toFixed(0)} s`);
    else setStatus("live", `live · run ${window.flightloopRun || ""}`);
  }
  if (state && displayDirty) {
    displayDirty = false;
    const d = derived(state);
    ctx.clearRect(0, 0, W, H);
    drawAttitude(d);
    const targets = autopilot ? autopilot.targets : {};
    const speedBug = targets.cas_mps !== undefined ? targets.cas_mps * KT_PER_MPS : null;
    const altitudeBug = targets.altitude_m !== undefined ? targets.altitude_m * FT_PER_M : null;
    drawTape(CX - ADI_R - 80, 70, d.cas_kt, 5, 2, "CAS kt", "right", speedBug);
    drawTape(CX + ADI_R + 10, 80, d.alt_ft, 100, 5, "ALT ft", "left", altitudeBug);
    drawVerticalSpeed(d);
    drawHeading(d);
    drawAnnunciator();
    drawFooter(state, d);
    updateReadouts(state, d);
    drawPlot();
    drawn.push(now);
    while (drawn.length && now - drawn[0] > 1000) drawn.shift();
    el("page_hz").textContent = `${drawn.length} Hz`;
  } else if (!state && socket && socket.readyState === WebSocket.OPEN) {
    setStatus("stale", "waiting for the sim…");
  }
  requestAnimationFrame(draw);
}
requestAnimationFrame(draw);
