// adl-exec monitor page: folds the run's event records (events.jsonl, as the server streams
// them) into a view: the tree coloured by status, the running action, a node's last skill
// calls, camera frames, measured values over sim time and a filterable event log.
// Live: server-sent events from api/stream; replay: api/events and a time slider.
"use strict";

const Q = location.search;                       // ?token=...
const api = (path, extra) => "api/" + path + Q + (extra ? "&" + extra : "");
const $ = (id) => document.getElementById(id);
const SVGNS = "http://www.w3.org/2000/svg";
const BOX_W = 168, BOX_H = 22, COL_W = 196, ROW_H = 27, LOG_MAX = 400;
const LABELS = { joint_speed_max_rad_s: "fastest joint, rad/s", door_angle_deg: "door opening, deg",
  handle_angle_deg: "handle angle, deg", spoon_tilt_deg: "spoon tilt, deg",
  food_on_spoon: "food on the spoon, pieces", head_clearance_m: "head clearance, m" };
const label = (k) => LABELS[k] || k.replace(/_/g, " ").replace(/ (deg|m|rad s)$/, ", $1");

window.__seen = {};        // seq -> wall ms when a tick_status reached the page (benchmark)
window.__recv = {};        // seq -> wall ms when its stream message arrived (benchmark)
window.__connected = null; // wall ms when the live stream opened (earlier lines are history)
const HEAVY_MS = 250;      // the log, plots, pictures and details redraw at most this often
let lastHeavy = 0;

function freshState() {
  return { run: -1, task: "-", tree: [], byId: {}, status: {}, calls: {}, bySeq: {},
    tip: null, simTime: 0, state: "waiting", samples: [], camera: null, perception: null,
    log: [], kinds: new Set(), outcome: null };
}
let S = freshState();
let selected = null, dirty = false, treeDirty = true, all = [], mode = "live";

function apply(e) {
  if (e.kind === "run_start") {       // serve: each task is a new run in the same stream
    S = freshState();
    S.run = e.run; S.task = e.task || "-"; S.state = "starting";
    treeDirty = true;
  }
  if (typeof e.t_sim === "number") S.simTime = Math.max(S.simTime, e.t_sim);
  S.bySeq[e.seq] = e;
  S.kinds.add(e.kind);
  S.log.push(e);
  if (S.log.length > 5000) S.log.splice(0, 1000);
  switch (e.kind) {
    case "tree":
      S.tree = e.nodes; S.byId = {}; S.status = {}; S.calls = {};
      e.nodes.forEach((n) => { S.byId[n.id] = n; });
      S.state = "running"; treeDirty = true; break;
    case "tick_status":
      if (e.id) {
        S.status[e.id] = e.status;
        const n = S.byId[e.id];
        if (n && !n.children.length) {
          if (e.status === "RUNNING") S.tip = e.id;
          else if (S.tip === e.id) S.tip = null;
        }
        (e.calls || []).forEach((seq) => addCall(e.id, S.bySeq[seq]));
        if (n) n.message = e.message;
      }
      break;
    case "skill_call":
      if (e.node_id) addCall(e.node_id, e);
      break;
    case "sample": S.samples.push([e.t_sim || 0, e.values || {}]); break;
    case "camera":
      S.camera = e;
      // the perception picture: the latest frame with marks (a check like isFoodOnSpoon
      // reports no points: its frame shows only when no detector has drawn anything yet)
      if (e.perception && e.perception.length && (e.marks.length || !S.perception ||
          !S.perception.marks.length)) S.perception = e;
      break;
    case "command": if (e.command === "pause") S.state = "paused";
      else if (e.command === "resume") S.state = "running"; break;
    case "stop": S.state = "stopping"; break;
    case "standstill": S.state = "stopped (arm at standstill, " + e.latency_s + " s)"; break;
    case "verdict": S.outcome = e.outcome; S.state = "ended: " + e.outcome; break;
    case "run_end": S.state = "ended: " + e.outcome; S.tip = null; break;
  }
  dirty = true;
}

function addCall(id, call) {
  if (!call) return;
  const list = S.calls[id] || (S.calls[id] = []);
  if (!list.includes(call)) list.push(call);
  if (list.length > 8) list.shift();
}

// ---- tree graph: depth -> column, leaves -> rows, parents centred on their children ----
function layout() {
  const pos = {};
  let row = 0;
  const roots = S.tree.filter((n) => !n.parent);
  function place(n) {
    if (!n.children.length) { pos[n.id] = [n.depth, row++]; return pos[n.id][1]; }
    const ys = n.children.map((c) => place(S.byId[c]));
    pos[n.id] = [n.depth, (Math.min(...ys) + Math.max(...ys)) / 2];
    return pos[n.id][1];
  }
  roots.forEach(place);
  return { pos, rows: row };
}

function drawTree() {
  const svg = $("tree");
  svg.replaceChildren();
  if (!S.tree.length) return;
  const { pos, rows } = layout();
  const depth = Math.max(...S.tree.map((n) => n.depth));
  svg.setAttribute("width", (depth + 1) * COL_W + 10);
  svg.setAttribute("height", rows * ROW_H + 10);
  const xy = (id) => [5 + pos[id][0] * COL_W, 5 + pos[id][1] * ROW_H];
  S.tree.forEach((n) => {
    if (!n.parent) return;
    const [x0, y0] = xy(n.parent), [x1, y1] = xy(n.id);
    const p = document.createElementNS(SVGNS, "path");
    const xm = x0 + BOX_W + (COL_W - BOX_W) / 2;
    p.setAttribute("d", `M${x0 + BOX_W},${y0 + BOX_H / 2} H${xm} V${y1 + BOX_H / 2} H${x1}`);
    p.setAttribute("class", "edge");
    svg.appendChild(p);
  });
  S.tree.forEach((n) => {
    const [x, y] = xy(n.id);
    const g = document.createElementNS(SVGNS, "g");
    g.setAttribute("class", "node");
    g.setAttribute("data-id", n.id);
    g.setAttribute("data-name", n.name);
    g.setAttribute("transform", `translate(${x},${y})`);
    const r = document.createElementNS(SVGNS, "rect");
    r.setAttribute("width", BOX_W); r.setAttribute("height", BOX_H);
    const t = document.createElementNS(SVGNS, "text");
    t.setAttribute("x", 5); t.setAttribute("y", 15);
    t.textContent = n.name.length > 26 ? n.name.slice(0, 25) + "…" : n.name;
    const tip = document.createElementNS(SVGNS, "title");
    tip.textContent = `${n.name} (${n.kind})`;
    g.append(r, t, tip);
    g.addEventListener("click", () => { selected = n.id; dirty = true; lastHeavy = 0; });
    svg.appendChild(g);
  });
  treeDirty = false;
}

let shownTip = null;
function paintTree() {
  if (S.tip !== shownTip) {          // keep the running action in view
    shownTip = S.tip;
    const g = S.tip && document.querySelector(`#tree .node[data-id="${S.tip}"]`);
    if (g) g.scrollIntoView({ block: "nearest", inline: "nearest" });
  }
  document.querySelectorAll("#tree .node").forEach((g) => {
    const id = g.getAttribute("data-id");
    const st = S.status[id] || "INVALID";
    const cls = "node " + st + (id === S.tip ? " tip" : "") + (id === selected ? " selected" : "");
    if (g.getAttribute("class") !== cls) g.setAttribute("class", cls);
    g.setAttribute("data-status", st);
  });
}

// ---- side panels ----
function esc(s) { return String(s).replace(/[&<>]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;" })[c]); }
function pre(v) { return "<pre>" + esc(JSON.stringify(v, null, 1)) + "</pre>"; }

function drawDetails() {
  const n = selected && S.byId[selected];
  if (!n) { $("nodeinfo").textContent = "click a node"; return; }
  const calls = S.calls[n.id] || [];
  let h = `<b>${esc(n.name)}</b> <i>${esc(n.kind)}</i> — <b>${S.status[n.id] || "INVALID"}</b>`;
  if (n.message) h += `<div>${esc(n.message)}</div>`;
  if (n.skills && n.skills.length) h += `<div>calls: ${esc(n.skills.join(", "))}</div>`;
  if (!calls.length) h += "<div>no skill call yet</div>";
  const last = calls[calls.length - 1];
  if (last) {
    h += `<div class="lastcall">last call <b>${esc(last.call)}</b> (${esc(last.skill)}) ` +
      `${esc(last.status)} at sim ${(last.t_sim || 0).toFixed(2)} s, ` +
      `${last.sim_s} s sim / ${last.wall_s} s wall</div>`;
    if (last.reason) h += `<div>reason: ${esc(last.reason)}</div>`;
    h += "inputs" + pre(last.inputs) + "outputs" + pre(last.outputs);
    if (calls.length > 1) h += "earlier: " + calls.slice(0, -1).map((c) => esc(c.call) + " " + esc(c.status)).join("; ");
  }
  $("nodeinfo").innerHTML = h;
}

function imgSrc(rec, key) { return api("file/" + rec.run + "/" + rec[key]); }
function drawCamera() {
  const c = S.camera;
  if (c) {
    const rgb = imgSrc(c, "rgb");
    if ($("cam-rgb").dataset.src !== rgb) {
      $("cam-rgb").src = $("cam-rgb").dataset.src = rgb;
      $("cam-depth").src = imgSrc(c, "depth");
      $("cam-t").textContent = "sim " + (c.t_sim || 0).toFixed(1) + " s";
    }
  }
  const p = S.perception;
  if (p) {
    const src = imgSrc(p, "rgb");
    if ($("cam-perc").dataset.src !== src) {
      $("cam-perc").src = $("cam-perc").dataset.src = src;
      $("perc-what").textContent = p.perception.join(", ") + " (" + p.marks.length + " marks)";
    }
  }
}

function drawPlots() {
  const box = $("plots");
  const names = [];
  S.samples.forEach(([, v]) => Object.keys(v).forEach((k) => {
    if (typeof v[k] === "number" && !names.includes(k)) names.push(k);
  }));
  const keys = names.map((k) => [k, label(k)]);
  if (box.childElementCount !== keys.length) {
    box.replaceChildren(...keys.map(([k, label]) => {
      const d = document.createElement("div");
      d.className = "plot"; d.dataset.key = k;
      d.innerHTML = `<div>${label} <b class="v"></b></div><svg viewBox="0 0 300 80" preserveAspectRatio="none"><polyline fill="none" stroke="#1565c0" stroke-width="1.5"/></svg>`;
      return d;
    }));
  }
  const tMax = Math.max(1, ...S.samples.map(([t]) => t));
  keys.forEach(([k]) => {
    const d = box.querySelector(`[data-key="${k}"]`);
    const pts = S.samples.filter(([, v]) => typeof v[k] === "number").map(([t, v]) => [t, v[k]]);
    let lo = Math.min(...pts.map((p) => p[1])), hi = Math.max(...pts.map((p) => p[1]));
    if (hi - lo < 1e-9) { const pad = Math.abs(hi) * 0.1 || 1; hi += pad; lo -= pad; }
    d.querySelector("polyline").setAttribute("points", pts.map(([t, v]) =>
      `${(300 * t / tMax).toFixed(1)},${(76 - 72 * (v - lo) / (hi - lo)).toFixed(1)}`).join(" "));
    d.querySelector(".v").textContent = String(pts[pts.length - 1][1]) +
      `  [${+lo.toFixed(3)} … ${+hi.toFixed(3)}]`;
  });
}

function summary(e) {
  switch (e.kind) {
    case "tick_status": return `${e.node} ${e.status}${e.message ? " (" + e.message + ")" : ""}`;
    case "skill_call": return `${e.call} ${e.status}${e.reason ? ": " + e.reason : ""}`;
    case "action": return `${e.name} ${e.status} ${e.sim_s} s${e.reason ? ": " + e.reason : ""}`;
    case "sample": return Object.entries(e.values || {}).filter(([, v]) => typeof v === "number").map(([k, v]) => k + "=" + v).join(" ");
    case "camera": return e.rgb + (e.perception.length ? " after " + e.perception.join(", ") : "");
    default: {
      const o = Object.assign({}, e);
      ["t_wall", "t_sim", "kind", "seq", "run", "nodes", "traceback"].forEach((k) => delete o[k]);
      return JSON.stringify(o);
    }
  }
}

function drawLog() {
  const sel = $("kinds");
  if (sel.options.length - 1 !== S.kinds.size) {
    const cur = sel.value;
    sel.replaceChildren(new Option("all kinds", ""), ...[...S.kinds].sort().map((k) => new Option(k, k)));
    sel.value = cur;
  }
  let f = $("filter").value.trim().toLowerCase(), kind = sel.value;
  const m = f.match(/^kind:(\S+)\s*(.*)$/);
  if (m) { kind = m[1]; f = m[2]; }
  const rows = [];
  for (let i = S.log.length - 1; i >= 0 && rows.length < LOG_MAX; i--) {
    const e = S.log[i];
    if (kind && e.kind !== kind) continue;
    const text = summary(e);
    if (f && !(e.kind + " " + text).toLowerCase().includes(f)) continue;
    rows.push(`<div data-kind="${esc(e.kind)}"><span class="t">${e.t_sim == null ? "" : e.t_sim.toFixed(2)}</span><span class="k">${esc(e.kind)}</span>${esc(text)}</div>`);
  }
  $("log").innerHTML = rows.join("");
  $("count").textContent = `${rows.length} shown of ${S.log.length}`;
}

function render() {
  if (!dirty) return;
  const now = performance.timeOrigin + performance.now();
  if (treeDirty) drawTree();
  paintTree();
  $("task").textContent = S.task;
  $("simtime").textContent = S.simTime.toFixed(2);
  $("runstate").textContent = S.state;
  $("action").textContent = S.tip && S.byId[S.tip] ? S.byId[S.tip].name : "-";
  if (mode === "replay" || now - lastHeavy >= HEAVY_MS || S.state.startsWith("ended")) {
    drawDetails(); drawCamera(); drawPlots(); drawLog();
    lastHeavy = now;
    dirty = false;
  }
  for (let i = S.log.length - 1; i >= 0 && i >= S.log.length - 200; i--) {
    const e = S.log[i];
    if (e.kind === "tick_status" && !(e.seq in window.__seen)) window.__seen[e.seq] = now;
  }
}
function loop() { render(); requestAnimationFrame(loop); }

// ---- live or replay ----
async function command(word) {
  $("reply").textContent = word + "…";
  try {
    const r = await fetch(api("control/" + word), { method: "POST" });
    const j = await r.json();
    $("reply").textContent = j.message || j.error || j.detail || r.status;
  } catch (err) { $("reply").textContent = String(err); }
}

function seek(k) {
  S = freshState();
  for (let i = 0; i <= k && i < all.length; i++) apply(all[i]);
  const e = all[k];
  $("slidertime").textContent = e ? `event ${k + 1}/${all.length}, sim ${(e.t_sim || 0).toFixed(2)} s` : "";
  dirty = true;
}

async function start() {
  const info = await (await fetch(api("info"))).json();
  mode = info.mode;
  $("mode").textContent = mode;
  document.querySelectorAll("#buttons button").forEach((b) => {
    b.disabled = !info.controls.includes(b.dataset.cmd);
    b.addEventListener("click", () => command(b.dataset.cmd));
  });
  $("filter").addEventListener("input", () => { dirty = true; lastHeavy = 0; });
  $("kinds").addEventListener("change", () => { dirty = true; lastHeavy = 0; });
  requestAnimationFrame(loop);
  if (mode === "replay") {
    $("buttons").hidden = true;
    $("replaybar").hidden = false;
    all = await (await fetch(api("events"))).json();
    const sl = $("slider");
    sl.max = Math.max(0, all.length - 1); sl.value = sl.max;
    sl.addEventListener("input", () => seek(+sl.value));
    let timer = null;
    $("play").addEventListener("click", () => {
      if (timer) { clearInterval(timer); timer = null; $("play").textContent = "Play"; return; }
      if (+sl.value >= +sl.max) sl.value = 0;
      $("play").textContent = "Pause";
      timer = setInterval(() => {
        if (+sl.value >= +sl.max) { clearInterval(timer); timer = null; $("play").textContent = "Play"; return; }
        sl.value = +sl.value + 1; seek(+sl.value);
      }, 40);
    });
    seek(all.length - 1);
    return;
  }
  const es = new EventSource(api("stream", "since=0"));
  es.onopen = () => { window.__connected = performance.timeOrigin + performance.now(); };
  es.onmessage = (m) => {
    const e = JSON.parse(m.data);
    if (e.kind === "tick_status") window.__recv[e.seq] = performance.timeOrigin + performance.now();
    apply(e);
  };
  es.onerror = () => { $("runstate").textContent = S.state + " (stream closed)"; };
}
start();
