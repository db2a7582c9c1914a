// lightgap explore: builds the controls from /api/scenes, sends views over /ws, shows the frames.
"use strict";

const $ = (id) => document.getElementById(id);
const state = { info: null, ws: null, params: {}, lastSent: 0, timer: null, error: false,
                input: null, pending: [], views: {}, view: 0 };
// latency, from the page's own clock: for each view, when the control moved (input), when the view
// was sent, and when each pane's first frame arrived and was decoded for the next paint
window.lightgapTimings = [];
const THROTTLE_MS = 100;      // at most one view per 100 ms while a slider moves (the server drops stale work)
const METRIC_LABELS = { missing_reflected: "missing reflected light", missing_energy: "missing energy (all light)", relmse: "relMSE", flip: "FLIP" };

function status(text, isError) {
  const s = $("status");
  s.textContent = text;
  s.className = isError ? "error" : "";
}

function sceneInfo() {
  return state.info.scenes.find((s) => s.name === $("scene").value);
}

function labelled(text, input, out) {
  const label = document.createElement("label");
  label.append(text + " ", input);
  if (out) label.append(" ", out);
  return label;
}

// one control per typed scene parameter: slider (log scale when high/low > 100), select, checkbox
function buildSceneControls() {
  const box = $("scene-params");
  box.querySelectorAll("label").forEach((l) => l.remove());
  const info = sceneInfo();
  $("look").textContent = info.look;
  state.params = {};
  for (const p of info.parameters) {
    let input, out = null;
    if (p.kind === "resolution") {
      input = document.createElement("select");
      for (const n of [64, 128, 256]) input.append(new Option(String(n), String(n)));
      input.value = String([64, 128, 256].includes(p.default) ? p.default : 128);
      state.params[p.name] = Number(input.value);
      input.onchange = () => { state.params[p.name] = Number(input.value); schedule(); };
    } else if (p.kind === "str" && p.choices.length) {
      input = document.createElement("select");
      for (const c of p.choices) input.append(new Option(c, c));
      input.value = p.default;
      input.onchange = () => { state.params[p.name] = input.value; schedule(); };
    } else if (p.kind === "bool") {
      input = document.createElement("input");
      input.type = "checkbox";
      input.checked = !!p.default;
      input.onchange = () => { state.params[p.name] = input.checked; schedule(); };
    } else if ((p.kind === "float" || p.kind === "int") && p.low !== null && p.high !== null) {
      input = document.createElement("input");
      input.type = "range";
      out = document.createElement("output");
      const log = p.low > 0 && p.high / p.low > 100;
      const toValue = (t) => {
        const v = log ? p.low * Math.pow(p.high / p.low, t) : p.low + (p.high - p.low) * t;
        return p.kind === "int" ? Math.round(v) : Number(v.toPrecision(4));
      };
      const toSlider = (v) => log ? Math.log(v / p.low) / Math.log(p.high / p.low) : (v - p.low) / (p.high - p.low);
      input.min = 0; input.max = 1000; input.step = 1;
      input.value = Math.round(1000 * toSlider(p.default));
      out.textContent = p.default;
      input.dataset.param = p.name;
      input.oninput = () => {
        const v = toValue(input.value / 1000);
        out.textContent = v;
        state.params[p.name] = v;
        schedule();
      };
    } else {
      continue;              // rgb and unbounded values: the command line's --set
    }
    input.id = "param-" + p.name;
    input.title = p.help;
    box.append(labelled(p.name, input, out));
  }
}

// pane A's method options (the method table's typed options): checkbox, number, text
function buildMethodOptions() {
  const box = $("options-a");
  box.textContent = "";
  const name = $("method-a").value.split(":")[0];
  const method = state.info.methods[name];
  if (!method) return;
  for (const [key, o] of Object.entries(method.options)) {
    if (o.kind === "names") continue;
    let input;
    if (o.kind === "bool") {
      input = document.createElement("select");
      for (const v of ["", "true", "false"]) input.append(new Option(v || "(default)", v));
    } else if (o.choices) {     // e.g. lightpaths' show: one class, or "-name" for all classes but one
      input = document.createElement("select");
      input.append(new Option("(default)", ""));
      for (const v of o.choices) input.append(new Option(v.startsWith("-") ? "all but " + v.slice(1) : v, v));
    } else {
      input = document.createElement("input");
      input.type = o.kind === "str" || o.kind === "rgb" ? "text" : "number";   // rgb: "r,g,b" or one number
      if (o.low !== null && input.type === "number") input.min = o.low;
      if (o.high !== null && input.type === "number") input.max = o.high;
      if (o.kind === "float") input.step = "0.05";
      input.placeholder = "(default)";
    }
    input.dataset.option = key;
    input.onchange = () => { composeMethod(name); schedule(); };
    box.append(labelled(key, input));
  }
}

function composeMethod(name) {
  const options = [];
  $("options-a").querySelectorAll("[data-option]").forEach((el) => {
    if (el.value !== "") options.push(el.dataset.option + "=" + el.value);
  });
  $("method-a").value = options.length ? name + ":" + options.join(",") : name;
}

function view() {
  return {
    type: "view", scene: $("scene").value, params: state.params,
    methods: [$("method-a").value.trim(), $("method-b").value.trim()],
    exposure: Number($("exposure").value), tonemap: $("tonemap").value,
  };
}

// throttle: the first change goes at once, later ones at most every THROTTLE_MS, the last always
function schedule() {
  if (state.input === null) state.input = performance.now();   // the first change this view answers
  const wait = state.lastSent + THROTTLE_MS - Date.now();
  if (wait <= 0) return send();
  if (!state.timer) state.timer = setTimeout(() => { state.timer = null; send(); }, wait);
}

function send() {
  if (!state.ws || state.ws.readyState !== WebSocket.OPEN) return;
  state.lastSent = Date.now();
  state.error = false;
  const now = performance.now();
  state.pending.push({ input: state.input === null ? now : state.input, sent: now });
  state.input = null;
  state.lastKind = "view";
  state.ws.send(JSON.stringify(view()));
}

function fmt(v) {
  if (v === null || v === undefined) return "—";
  return Math.abs(v) >= 0.01 || v === 0 ? v.toFixed(4) : v.toExponential(2);
}

function showNumbers(msg) {
  const body = $("numbers").querySelector("tbody");
  body.textContent = "";
  for (const [k, v] of Object.entries(msg.metrics || {})) {
    const tr = document.createElement("tr");
    const pm = (msg.plus_minus || {})[k];
    for (const text of [METRIC_LABELS[k] || k, fmt(v), pm === undefined ? "" : "± " + fmt(pm)]) {
      const td = document.createElement("td");
      td.textContent = text;
      tr.append(td);
    }
    body.append(tr);
  }
}

function onMessage(event) {
  let msg;
  try { msg = JSON.parse(event.data); } catch (e) { return status("bad message from the server", true); }
  if (msg.type === "error") {
    if (state.lastKind === "view") state.pending.shift();     // that view was refused: no ack will come
    state.error = true;
    return status("error: " + msg.message, true);
  }
  if (msg.type === "saved") return status("saved to " + msg.folder);
  if (msg.type === "view") {
    state.view = msg.view;
    state.views[msg.view] = state.pending.shift() || null;
    clearLadder("ask again for this view");
    return status("rendering " + msg.scene + "…");
  }
  if (msg.type === "rung") return showRung(msg);
  if (msg.type === "ladder") return status("bounce ladder: " + msg.rows.length + " rungs at " +
                                           (msg.rows[0] ? msg.rows[0].spp : 0) + " spp");
  if (msg.type !== "frame") return;
  const received = performance.now();
  const img = $("pane-" + msg.pane);
  img.src = "data:image/png;base64," + msg.png;
  const timing = state.views[msg.view];
  if (timing && (msg.pane === "a" || msg.pane === "b")) {
    // per pane: its first frame of this view ("first", a preview unless it came from the cache) and
    // its first full one ("full": the local pane's view spp, the path pane's first accumulated frame)
    const kinds = ["first", "full"].filter((k) => !timing[msg.pane + k] && (k === "first" || !msg.preview));
    for (const k of kinds) timing[msg.pane + k] = true;
    if (kinds.length) img.decode().then(() => requestAnimationFrame(() => {
      const painted = performance.now();
      for (const kind of kinds) {
        window.lightgapTimings.push({ view: msg.view, pane: msg.pane, kind: kind, spp: msg.spp,
          preview: !!msg.preview, cached: !!msg.cached, input: timing.input, sent: timing.sent,
          received: received, painted: painted });
      }
    }), () => {});
  }
  if (msg.pane === "a" || msg.pane === "b") {
    const label = $("label-" + msg.pane);
    label.textContent = msg.method + " (" + msg.spp + " spp" + (msg.preview ? " preview" : "") +
      (msg.cached ? ", from the cache" : "") + (msg.rebuilt ? ", scene rebuilt" : "") + ")";
    label.dataset.spp = msg.spp;
  }
  showNumbers(msg);
  if (state.error) return;     // an error stays in the status line until the next view is sent
  status((msg.done ? "done" : "accumulating") + ": path " + ($("label-b").dataset.spp || 0) + " spp" +
         (msg.kernels !== undefined ? ", kernels compiled " + msg.kernels : ""));
}

// the bounce ladder: one row per rung (path = 100 %, then depth:1, depth:2, …), with its picture
function clearLadder(note) {
  const body = $("ladder").querySelector("tbody");
  const shown = body.children.length > 0 || $("ladder-note").textContent !== "";
  body.textContent = "";
  $("ladder-note").textContent = shown ? note || "" : "";      // "ask again" only where a ladder was shown
}

function percent(v) {
  return v === null || v === undefined ? "—" : (100 * v).toFixed(1) + " %";
}

function showRung(msg) {
  if (msg.view !== state.view) return;
  const tr = document.createElement("tr");
  tr.dataset.depth = msg.depth === null ? "path" : String(msg.depth);
  const cells = [msg.depth === null ? "path (unbounded)" : "max_depth " + msg.depth,
                 percent(msg.share), msg.depth === null ? "" : percent(msg.added)];
  for (const text of cells) {
    const td = document.createElement("td");
    td.textContent = text;
    tr.append(td);
  }
  for (const png of [msg.png, msg.added_png]) {
    const td = document.createElement("td");
    if (png) {
      const img = document.createElement("img");
      img.className = "rung";
      img.src = "data:image/png;base64," + png;
      td.append(img);
    }
    tr.append(td);
  }
  $("ladder").querySelector("tbody").append(tr);
  $("ladder-note").textContent = msg.spp + " spp per rung, seed 0" + (msg.cached ? " (from the cache)" : "");
}

function askLadder() {
  if (!state.ws || state.ws.readyState !== WebSocket.OPEN) return;
  clearLadder();
  $("ladder-note").textContent = "rendering the bounce ladder…";
  state.lastKind = "ladder";
  state.ws.send(JSON.stringify({ type: "ladder" }));
}

function connect() {
  const ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  state.ws = ws;
  ws.onopen = () => { status("connected"); send(); };
  ws.onmessage = onMessage;
  ws.onclose = () => { status("disconnected from the server; reload the page", true); };
}

function setWipe() {
  const v = $("wipe").value;
  $("pane-a").style.clipPath = "inset(0 " + (100 - v) + "% 0 0)";
  $("split").style.left = v + "%";
}

async function main() {
  try {
    const response = await fetch("/api/scenes");
    state.info = await response.json();
  } catch (e) {
    return status("cannot load the scene list: " + e, true);
  }
  for (const s of state.info.scenes) $("scene").append(new Option(s.name + " — " + s.title, s.name));
  $("scene").value = state.info.defaults.scene;
  for (const t of state.info.tonemaps) $("tonemap").append(new Option(t, t));
  $("scene").onchange = () => { buildSceneControls(); schedule(); };
  $("method-a").onchange = () => { buildMethodOptions(); schedule(); };
  $("method-b").onchange = schedule;
  $("exposure").oninput = () => { $("exposure-value").textContent = $("exposure").value; schedule(); };
  $("tonemap").onchange = schedule;
  $("wipe").oninput = setWipe;
  const stack = $("stack");
  const hold = (on) => () => stack.classList.toggle("flicker", on);
  $("flicker").onpointerdown = hold(true);
  $("flicker").onpointerup = hold(false);
  $("flicker").onpointerleave = hold(false);
  $("save").onclick = () => {
    if (!state.ws) return;
    state.lastKind = "save";
    state.ws.send(JSON.stringify({ type: "save" }));
  };
  $("ask-ladder").onclick = askLadder;
  buildSceneControls();
  buildMethodOptions();
  setWipe();
  connect();
}

main();
