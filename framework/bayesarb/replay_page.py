"""The self-contained replay page: one HTML file with its CSS, script and data inline.

No network and no server: a Content-Security-Policy forbids every fetch, the drawing is
on ``<canvas>``, and the document from :func:`bayesarb.replay.replay_document` sits in a
``<script type="application/json">`` element with ``<``, ``>`` and ``&`` escaped, so no
name read from a file (scenario, arm, behavior, node, state) can close it. The script
puts every name into the page with ``textContent``, never as markup.
"""

from __future__ import annotations

import html
import json
from typing import Any

__all__ = ["render_page"]


def _embed(doc: Any) -> str:
    text = json.dumps(doc, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def render_page(doc: dict[str, Any]) -> str:
    """The whole page for a replay document."""
    seed = "" if doc.get("seed") is None else f", seed {doc['seed']}"
    title = f"{doc.get('scenario', '')}{seed}: bayesarb replay"
    return (_PAGE.replace("@@TITLE@@", html.escape(title, quote=True))
            .replace("@@DATA@@", _embed(doc)))


_PAGE = r"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>@@TITLE@@</title>
<style>
body { font: 13px/1.35 system-ui, -apple-system, "Segoe UI", sans-serif; margin: 10px 14px; color: #222; background: #fafafa; }
h1 { font-size: 17px; margin: 0 0 2px 0; }
#subtitle { color: #555; margin-bottom: 8px; }
#controls { display: flex; align-items: center; gap: 6px; flex-wrap: wrap; position: sticky; top: 0; background: #fafafa; padding: 4px 0; z-index: 2; }
#controls button { min-width: 34px; padding: 3px 8px; }
#play { min-width: 60px; }
#slider { flex: 1; min-width: 240px; }
#clock { font-variant-numeric: tabular-nums; min-width: 170px; }
#arms { display: flex; gap: 14px; flex-wrap: wrap; align-items: flex-start; }
.arm { background: #fff; border: 1px solid #ddd; border-radius: 6px; padding: 8px; display: flex; gap: 10px; flex-wrap: wrap; }
.arm h2 { font-size: 14px; margin: 0 0 4px 0; }
.arm .outcome { color: #555; font-weight: normal; }
.panel { width: 270px; }
.panel h3 { font-size: 12px; margin: 8px 0 2px 0; color: #666; }
.note { color: #888; font-style: italic; }
.selected { font-size: 14px; }
.selected b { color: #1f4e99; }
table.acts { border-collapse: collapse; width: 100%; }
table.acts td { padding: 1px 3px; white-space: nowrap; }
td.barcell { width: 55%; }
.bar { position: relative; height: 12px; background: #eee; }
.bar .fill { position: absolute; left: 0; top: 0; bottom: 0; background: #7aa6d6; }
.bar .fill.off { background: #c8c8c8; }
.bar .fill.win { background: #1f4e99; }
.bar .theta { position: absolute; top: -2px; bottom: -2px; width: 2px; background: #d62728; }
.num { font-variant-numeric: tabular-nums; text-align: right; }
.chip { display: inline-block; background: #e8f0e0; border: 1px solid #b8d0a8; border-radius: 9px; padding: 0 7px; margin: 1px; }
.events { max-height: 110px; overflow-y: auto; margin: 0; padding-left: 22px; position: relative; }
.events li { cursor: pointer; }
.events li.past { color: #222; }
.events li.future { color: #aaa; }
.events li.now { font-weight: bold; color: #b00; }
.readings { display: flex; gap: 2px; align-items: flex-end; height: 34px; }
.readings div { width: 12px; background: #d62728; }
#timelines { background: #fff; border: 1px solid #ddd; border-radius: 6px; margin-top: 10px; padding: 6px; }
#legend span { margin-right: 14px; }
#help { color: #777; margin-top: 6px; }
canvas { display: block; }
</style>
</head>
<body>
<h1 id="title"></h1>
<div id="subtitle"></div>
<div id="controls">
  <button id="first" title="first tick (Home)">|&#x25C0;</button>
  <button id="back" title="one tick back (&#x2190;)">&#x25C0;</button>
  <button id="play" title="play / pause (space)">play</button>
  <button id="fwd" title="one tick on (&#x2192;)">&#x25B6;</button>
  <button id="last" title="last tick (End)">&#x25B6;|</button>
  <label>speed <select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option><option>4</option><option>8</option></select>&#xD7;</label>
  <input type="range" id="slider" min="0" max="0" value="0" step="1" aria-label="tick">
  <span id="clock"></span>
</div>
<div id="arms"></div>
<div id="timelines"><div id="legend"></div><canvas id="timeline"></canvas><div id="timeline-note" class="note"></div></div>
<div id="help">Keys: space play/pause, &#x2190; &#x2192; one tick, shift+&#x2190; &#x2192; ten ticks, Home/End, + and &#x2212; speed. Click a timeline or an event to jump there.</div>
<script type="application/json" id="replay-data">@@DATA@@</script>
<script>
"use strict";
(function () {
const D = JSON.parse(document.getElementById("replay-data").textContent);
const EPS = D.episodes;
const COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"];
const OBST = ["#222222", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"];
const ROBOT = "#1f4e99";
const nTicks = Math.max.apply(null, EPS.map(function (e) { return e.ticks; }));
const state = { cur: 0, playing: false, speed: 1, acc: 0, last: null };
const dt = D.control_step || (EPS[0].t.length > 1 ? EPS[0].t[1] - EPS[0].t[0] : 0.1);

function el(tag, cls, text) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined && text !== null) e.textContent = String(text);
  return e;
}
function fmt(v, n) { return (v === null || v === undefined) ? "-" : Number(v).toFixed(n); }
function tickOf(ep, i) { return Math.min(i, ep.ticks - 1); }

const SEED = D.seed === null || D.seed === undefined ? "" : ", seed " + D.seed;
document.getElementById("title").textContent = D.scenario + SEED;
document.title = D.scenario + SEED + ": bayesarb replay";
document.getElementById("subtitle").textContent = EPS.map(function (e) { return e.arm + ": " + e.outcome; }).join("  \u00B7  ") + "  \u00B7  " + D.source;

// -- the arena: world to canvas -------------------------------------------------------------
function bounds() {
  if (D.scene) return [0, 0, D.scene.width, D.scene.height];
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  EPS.forEach(function (ep) {
    const all = [[ep.x, ep.y]].concat(Object.keys(ep.obstacles).map(function (k) { return [ep.obstacles[k].x, ep.obstacles[k].y]; }));
    all.forEach(function (xy) { for (let i = 0; i < xy[0].length; i++) { if (xy[0][i] === null) continue;
      x0 = Math.min(x0, xy[0][i]); x1 = Math.max(x1, xy[0][i]); y0 = Math.min(y0, xy[1][i]); y1 = Math.max(y1, xy[1][i]); } });
  });
  const m = 0.1;
  return [x0 - m, y0 - m, x1 + m, y1 + m];
}
const B = bounds();
// one activation scale for every arm, so that bars compare across arms and ticks
let ACT_TOP = 0;
EPS.forEach(function (ep) {
  if (!ep.activation) return;
  ep.modules.forEach(function (m) { (ep.activation[m] || []).forEach(function (a) { if (a !== null) ACT_TOP = Math.max(ACT_TOP, a); }); });
  (ep.theta || []).forEach(function (a) { if (a !== null) ACT_TOP = Math.max(ACT_TOP, a); });
});
ACT_TOP = ACT_TOP > 0 ? ACT_TOP * 1.05 : 1;
const ARENA_PX = 340;
function makeView(ep, k) {
  const card = el("section", "arm");
  card.dataset.arm = ep.arm;
  const left = el("div");
  const h = el("h2", null, ep.arm);
  h.style.color = COLORS[k % COLORS.length];
  h.appendChild(el("span", "outcome", "  " + ep.outcome));
  left.appendChild(h);
  const cv = el("canvas", "arena");
  const pad = 12, span = Math.max(B[2] - B[0], B[3] - B[1]);
  const scale = (ARENA_PX - 2 * pad) / span;
  cv.width = Math.round((B[2] - B[0]) * scale + 2 * pad);
  cv.height = Math.round((B[3] - B[1]) * scale + 2 * pad);
  cv.dataset.scale = scale; cv.dataset.ox = pad - B[0] * scale; cv.dataset.oy = cv.height - pad + B[1] * scale;
  left.appendChild(cv);
  if (D.scene_note) left.appendChild(el("div", "note", D.scene_note));
  if (!D.sensors || !Object.keys(D.sensors).length) left.appendChild(el("div", "note", "IR rays not drawn: the sensors declare no directions"));
  card.appendChild(left);
  const panel = el("div", "panel");
  card.appendChild(panel);
  const v = { ep: ep, k: k, cv: cv, ctx: cv.getContext("2d"), scale: scale,
    X: function (x) { return pad + (x - B[0]) * scale; }, Y: function (y) { return cv.height - pad - (y - B[1]) * scale; } };
  buildPanel(v, panel);
  document.getElementById("arms").appendChild(card);
  return v;
}

function drawArena(v, i) {
  const ep = v.ep, c = v.ctx, X = v.X, Y = v.Y, s = v.scale, t = tickOf(ep, i);
  c.clearRect(0, 0, v.cv.width, v.cv.height);
  c.fillStyle = "#ffffff"; c.fillRect(0, 0, v.cv.width, v.cv.height);
  const S = D.scene;
  if (S) {
    const g = S.goal;
    c.fillStyle = "rgba(255, 200, 0, 0.30)"; c.beginPath(); c.arc(X(g[0]), Y(g[1]), g[2] * s, 0, 2 * Math.PI); c.fill();
    c.fillStyle = "#f0a000"; c.beginPath(); c.arc(X(g[0]), Y(g[1]), 5, 0, 2 * Math.PI); c.fill();
    c.strokeStyle = "#8b4513"; c.lineWidth = 3; c.strokeRect(X(0), Y(S.height), S.width * s, S.height * s);
    S.walls.forEach(function (w) { c.beginPath(); c.moveTo(X(w[0]), Y(w[1])); c.lineTo(X(w[2]), Y(w[3])); c.stroke(); });
    c.lineWidth = 1.2; c.strokeStyle = "#555";
    S.cylinders.forEach(function (cy) { c.fillStyle = "#f4f4f4"; c.beginPath(); c.arc(X(cy[0]), Y(cy[1]), cy[2] * s, 0, 2 * Math.PI); c.fill(); c.stroke(); });
  }
  const rObst = S ? S.obstacle_radius : D.robot_radius;
  Object.keys(ep.obstacles).forEach(function (name, k) {
    const o = ep.obstacles[name], col = OBST[k % OBST.length];
    c.strokeStyle = col; c.globalAlpha = 0.45; c.lineWidth = 1; c.beginPath();
    let pen = false;
    for (let j = 0; j <= t; j++) { if (o.x[j] === null) { pen = false; continue; } if (!pen) { c.moveTo(X(o.x[j]), Y(o.y[j])); pen = true; } else c.lineTo(X(o.x[j]), Y(o.y[j])); }
    c.stroke(); c.globalAlpha = 1;
    if (o.x[t] !== null) { c.fillStyle = col; c.beginPath(); c.arc(X(o.x[t]), Y(o.y[t]), rObst * s, 0, 2 * Math.PI); c.fill(); }
  });
  // the robot's trail, then its body, heading and IR rays
  c.strokeStyle = "rgba(31, 119, 180, 0.55)"; c.lineWidth = 1.6; c.beginPath(); c.moveTo(X(ep.x[0]), Y(ep.y[0]));
  for (let j = 1; j <= t; j++) c.lineTo(X(ep.x[j]), Y(ep.y[j]));
  c.stroke();
  const x = ep.x[t], y = ep.y[t], h = ep.h[t], r = D.robot_radius;
  Object.keys(D.sensors || {}).forEach(function (name) {
    const g = D.sensors[name], vals = (ep.readings[name] || [])[t];
    if (!g.range_m) return;
    g.directions_deg.forEach(function (a, q) {
      const th = h + a * Math.PI / 180, ox = x + r * Math.cos(th), oy = y + r * Math.sin(th);
      const f = vals && vals[q] !== null && vals[q] !== undefined ? Math.min(1, vals[q] / g.full_scale) : 0;
      c.strokeStyle = "rgba(214, 39, 40, " + (0.15 + 0.85 * f) + ")"; c.lineWidth = 1 + 2.5 * f;
      c.beginPath(); c.moveTo(X(ox), Y(oy)); c.lineTo(X(ox + g.range_m * Math.cos(th)), Y(oy + g.range_m * Math.sin(th))); c.stroke();
    });
  });
  c.fillStyle = ROBOT; c.beginPath(); c.arc(X(x), Y(y), r * s, 0, 2 * Math.PI); c.fill();
  c.strokeStyle = "#ffffff"; c.lineWidth = 2; c.beginPath(); c.moveTo(X(x), Y(y)); c.lineTo(X(x + r * Math.cos(h)), Y(y + r * Math.sin(h))); c.stroke();
  ep.events.forEach(function (e) {
    if (e.index > t) return;
    if (e.kind === "collision") { c.strokeStyle = "#d62728"; c.lineWidth = 3; const px = X(ep.x[e.index]), py = Y(ep.y[e.index]);
      c.beginPath(); c.moveTo(px - 8, py - 8); c.lineTo(px + 8, py + 8); c.moveTo(px + 8, py - 8); c.lineTo(px - 8, py + 8); c.stroke(); }
    if (e.kind === "avoidance") { c.strokeStyle = "rgba(214, 39, 40, 0.6)"; c.lineWidth = 1.2; c.setLineDash([3, 3]);
      c.beginPath(); c.arc(X(ep.x[e.index]), Y(ep.y[e.index]), 0.05 * s, 0, 2 * Math.PI); c.stroke(); c.setLineDash([]); }
  });
}

// -- the current-tick panel ---------------------------------------------------------------------
function section(panel, title, note) {
  panel.appendChild(el("h3", null, title));
  const box = el("div");
  panel.appendChild(box);
  if (note) box.appendChild(el("div", "note", note));
  return box;
}
function buildPanel(v, panel) {
  const ep = v.ep, n = ep.notes || {};
  v.sel = el("div", "selected"); panel.appendChild(v.sel);
  const actBox = section(panel, "activation (\u03B8 in red) and \u03B2", n.activation);
  v.rows = {};
  if (ep.activation) {
    v.top = ACT_TOP;
    const tab = el("table", "acts");
    ep.modules.forEach(function (m) {
      if (!ep.activation[m]) return;
      const tr = el("tr"); tr.dataset.module = m;
      tr.appendChild(el("td", null, m));
      const cell = el("td", "barcell"), bar = el("div", "bar"), fill = el("div", "fill"), th = el("div", "theta");
      bar.appendChild(fill); bar.appendChild(th); cell.appendChild(bar); tr.appendChild(cell);
      const val = el("td", "num act-value"); val.dataset.module = m; tr.appendChild(val);
      const beta = el("td", "num beta-value"); beta.dataset.module = m; tr.appendChild(beta);
      tab.appendChild(tr);
      v.rows[m] = { fill: fill, theta: th, val: val, beta: beta };
    });
    actBox.appendChild(tab);
    if (n.beta) actBox.appendChild(el("div", "note", n.beta));
  }
  v.effBox = section(panel, "effect nodes (posteriors)", n.effects);
  v.effRows = {};
  if (ep.effects) {
    ep.effects.nodes.forEach(function (node) {
      const d = el("div"); d.dataset.node = node;
      const head = el("div"); head.appendChild(el("b", null, node)); const gate = el("span"); head.appendChild(gate); d.appendChild(head);
      const tab = el("table", "acts"); const cells = [];
      ep.effects.states[node].forEach(function (s) {
        const tr = el("tr"); tr.appendChild(el("td", null, s));
        const cell = el("td", "barcell"), bar = el("div", "bar"), fill = el("div", "fill"); bar.appendChild(fill); cell.appendChild(bar); tr.appendChild(cell);
        const val = el("td", "num post-value"); tr.appendChild(val); tab.appendChild(tr); cells.push({ fill: fill, val: val });
      });
      d.appendChild(tab); v.effBox.appendChild(d); v.effRows[node] = { gate: gate, cells: cells };
    });
  }
  v.propBox = section(panel, "true propositions", n.propositions);
  v.props = el("div"); v.propBox.appendChild(v.props);
  v.readBox = section(panel, "readings", n.readings);
  v.readBars = {};
  Object.keys(ep.readings).forEach(function (name) {
    const line = el("div"); line.appendChild(el("span", null, name + " "));
    const box = el("div", "readings"); const bars = [];
    const width = ((ep.readings[name].find(function (r) { return r; })) || []).length;
    for (let q = 0; q < width; q++) { const b = el("div"); box.appendChild(b); bars.push(b); }
    line.appendChild(box); const txt = el("div", "num"); txt.style.textAlign = "left"; line.appendChild(txt);
    v.readBox.appendChild(line); v.readBars[name] = { bars: bars, txt: txt, full: (D.sensors[name] || {}).full_scale || 1023 };
  });
  const evBox = section(panel, "events", ep.events.length ? null : "no avoidance, collision or goal in this episode");
  v.evList = el("ol", "events"); evBox.appendChild(v.evList); v.evItems = [];
  ep.events.forEach(function (e) {
    const li = el("li", null, "tick " + e.tick + " (t = " + fmt(ep.t[e.index], 1) + " s): " + e.text);
    li.addEventListener("click", function () { seek(e.index); });
    v.evList.appendChild(li); v.evItems.push(li);
  });
}
function updatePanel(v, i) {
  const ep = v.ep, t = tickOf(ep, i);
  const name = function (k) { return k === null || k === undefined ? "none" : ep.modules[k]; };
  v.sel.textContent = "";
  v.sel.appendChild(document.createTextNode("selected: ")); v.sel.appendChild(el("b", null, name(ep.selected[t])));
  v.sel.appendChild(document.createTextNode("   running: " + name(ep.running[t]) + (i >= ep.ticks ? "  (episode ended at tick " + (ep.ticks - 1) + ")" : "")));
  v.sel.dataset.selected = name(ep.selected[t]);
  if (ep.activation) {
    const theta = ep.theta[t];
    Object.keys(v.rows).forEach(function (m) {
      const row = v.rows[m], a = ep.activation[m][t], ex = ep.executable[m][t];
      row.fill.style.width = (a === null ? 0 : Math.max(0, 100 * a / v.top)) + "%";
      row.fill.className = "fill" + (!ex ? " off" : "") + (ep.modules[ep.selected[t]] === m ? " win" : "");
      row.theta.style.left = (theta === null ? 0 : 100 * theta / v.top) + "%";
      row.val.textContent = fmt(a, 3); row.val.dataset.value = a === null ? "" : String(a);
      const b = ep.beta ? ep.beta[m][t] : 0;
      row.beta.textContent = "\u03B2 " + fmt(b, 3); row.beta.dataset.value = String(b);
    });
  }
  if (ep.effects) {
    ep.effects.nodes.forEach(function (node) {
      const r = v.effRows[node], p = ep.effects.posterior[node][t], g = ep.effects.gate[node][t], m = ep.effects.module[node][t];
      r.gate.textContent = g === null ? "  (not consulted)" : ("  gate " + (g ? "open" : "closed") + (m !== null && m !== undefined ? ", \u03B2 \u2192 " + ep.modules[m] : ""));
      r.cells.forEach(function (c, q) { const x = p ? p[q] : null; c.fill.style.width = (x === null ? 0 : 100 * x) + "%"; c.val.textContent = fmt(x, 3); });
    });
  }
  v.props.textContent = "";
  const ps = ep.propositions[t] || [];
  if (!ps.length) v.props.appendChild(el("span", "note", "none"));
  ps.forEach(function (k) { v.props.appendChild(el("span", "chip", ep.proposition_names[k])); });
  Object.keys(v.readBars).forEach(function (name) {
    const rb = v.readBars[name], vals = ep.readings[name][t] || [];
    rb.bars.forEach(function (b, q) { b.style.height = Math.max(1, 34 * (vals[q] || 0) / rb.full) + "px"; });
    rb.txt.textContent = vals.map(function (x) { return Math.round(x); }).join(" ");
  });
  let latest = null;
  ep.events.forEach(function (e, q) { v.evItems[q].className = e.index === t ? "now" : (e.index < t ? "past" : "future"); if (e.index <= t) latest = v.evItems[q]; });
  v.evList.scrollTop = latest ? Math.max(0, latest.offsetTop - 30) : 0;  // the latest event in view
}

// -- the timelines: behavior (the paper's Figure 3), heading, clearance ------------------------------
const TL = document.getElementById("timeline");
const TL_W = Math.max(700, Math.min(1600, document.getElementById("timelines").clientWidth - 14)), ROW_H = 110, LEFT = 110, RIGHT = 10;
// behaviors in the order of the paper's codes (Figure 3: 1 go straight, 2 turn left, ...), then the rest
const modulesAll = [];
EPS.forEach(function (ep) { ep.modules.forEach(function (m) { if (modulesAll.indexOf(m) < 0) modulesAll.push(m); }); });
const CODES = D.behavior_codes || {};
function codeOf(m) { return CODES[m] !== undefined ? CODES[m] : modulesAll.indexOf(m) + 1; }
modulesAll.sort(function (a, b) { return codeOf(a) - codeOf(b); });
const rowsTL = [{ title: "selected behavior" }, { title: "heading (deg)" }, { title: "min clearance (m)" }];
TL.width = TL_W; TL.height = ROW_H * rowsTL.length + 24;
const tMax = Math.max.apply(null, EPS.map(function (e) { return e.t[e.ticks - 1] || 0; })) || 1;
const tX = function (t) { return LEFT + (TL_W - LEFT - RIGHT) * t / tMax; };
const bg = document.createElement("canvas"); bg.width = TL.width; bg.height = TL.height;
(function drawStatic() {
  const c = bg.getContext("2d");
  c.fillStyle = "#fff"; c.fillRect(0, 0, bg.width, bg.height); c.font = "11px sans-serif";
  const series = [
    function (ep) { return ep.running.map(function (k) { return k === null ? null : modulesAll.indexOf(ep.modules[k]); }); },
    function (ep) { return ep.heading_deg; },
    function (ep) { return ep.clearance; }];
  rowsTL.forEach(function (row, r) {
    const top = r * ROW_H + 18, bot = top + ROW_H - 26;
    let lo = Infinity, hi = -Infinity;
    EPS.forEach(function (ep) { (series[r](ep) || []).forEach(function (y) { if (y !== null) { lo = Math.min(lo, y); hi = Math.max(hi, y); } }); });
    if (r === 0) { lo = -0.5; hi = modulesAll.length - 0.5; }
    if (!isFinite(lo)) { c.fillStyle = "#888"; c.fillText(row.title + ": not in these traces", LEFT, (top + bot) / 2); return; }
    if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
    const Y = function (y) { return bot - (bot - top) * (y - lo) / (hi - lo); };
    c.strokeStyle = "#ccc"; c.lineWidth = 1; c.strokeRect(LEFT, top, TL_W - LEFT - RIGHT, bot - top);
    c.fillStyle = "#333"; c.fillText(row.title, LEFT, top - 5);
    if (r === 0) modulesAll.forEach(function (m, k) { c.fillStyle = "#555"; c.fillText(codeOf(m) + " " + m, 4, Y(k) + 4); });
    else { c.fillStyle = "#555"; c.fillText(fmt(hi, r === 2 ? 3 : 0), LEFT - 40, top + 10); c.fillText(fmt(lo, r === 2 ? 3 : 0), LEFT - 40, bot); }
    if (r === 2 && lo < 0 && hi > 0) { c.strokeStyle = "#d62728"; c.setLineDash([4, 3]); c.beginPath(); c.moveTo(LEFT, Y(0)); c.lineTo(TL_W - RIGHT, Y(0)); c.stroke(); c.setLineDash([]); }
    EPS.forEach(function (ep, k) {
      const ys = series[r](ep); if (!ys) return;
      c.strokeStyle = COLORS[k % COLORS.length]; c.lineWidth = 1.4; c.setLineDash(k % 2 ? [5, 3] : []); c.beginPath();
      let pen = false, prev = null;
      for (let j = 0; j < ep.ticks; j++) {
        const y = ys[j]; if (y === null) { pen = false; continue; }
        const px = tX(ep.t[j]);
        if (!pen) { c.moveTo(px, Y(y)); pen = true; }
        else if (r === 0) { c.lineTo(px, Y(prev)); c.lineTo(px, Y(y)); } else c.lineTo(px, Y(y));
        prev = y;
      }
      c.stroke(); c.setLineDash([]);
    });
  });
  c.fillStyle = "#333"; c.fillText("time (s), 0 to " + fmt(tMax, 1), LEFT, TL.height - 6);
})();
const legend = document.getElementById("legend");
EPS.forEach(function (ep, k) { const s = el("span", null, (k % 2 ? "- - " : "\u2014 ") + ep.arm); s.style.color = COLORS[k % COLORS.length]; legend.appendChild(s); });
const notes = [];
EPS.forEach(function (ep) { if (ep.notes.clearance) notes.push(ep.arm + ": " + ep.notes.clearance); });
document.getElementById("timeline-note").textContent = notes.join("; ");
function drawTimeline(i) {
  const c = TL.getContext("2d");
  c.drawImage(bg, 0, 0);
  const ep = EPS.reduce(function (a, b) { return a.ticks >= b.ticks ? a : b; });
  const x = tX(ep.t[Math.min(i, ep.ticks - 1)]);
  c.strokeStyle = "#000"; c.lineWidth = 1.5; c.beginPath(); c.moveTo(x, 2); c.lineTo(x, TL.height - 20); c.stroke();
}
TL.addEventListener("click", function (ev) {
  const rect = TL.getBoundingClientRect(), t = (ev.clientX - rect.left - LEFT) / (TL_W - LEFT - RIGHT) * tMax;
  const ep = EPS.reduce(function (a, b) { return a.ticks >= b.ticks ? a : b; });
  let best = 0; for (let j = 0; j < ep.ticks; j++) if (Math.abs(ep.t[j] - t) < Math.abs(ep.t[best] - t)) best = j;
  seek(best);
});

// -- controls ----------------------------------------------------------------------------------------
const views = EPS.map(makeView);
const slider = document.getElementById("slider"), clock = document.getElementById("clock"), playBtn = document.getElementById("play");
slider.max = String(nTicks - 1);
function render() {
  const i = state.cur;
  views.forEach(function (v) { drawArena(v, i); updatePanel(v, i); });
  drawTimeline(i);
  slider.value = String(i);
  const ep = EPS.reduce(function (a, b) { return a.ticks >= b.ticks ? a : b; });
  clock.textContent = "tick " + i + " / " + (nTicks - 1) + "   t = " + fmt(ep.t[Math.min(i, ep.ticks - 1)], 1) + " s";
}
function seek(i) { state.cur = Math.max(0, Math.min(nTicks - 1, i | 0)); render(); }
function setPlaying(p) {
  state.playing = p && state.cur < nTicks - 1; playBtn.textContent = state.playing ? "pause" : "play";
  state.last = null; state.acc = 0; if (state.playing) requestAnimationFrame(frame);
}
function frame(ts) {
  if (!state.playing) return;
  if (state.last !== null) {
    state.acc += (ts - state.last) / 1000 * state.speed / dt;
    const steps = Math.floor(state.acc);
    if (steps > 0) { state.acc -= steps; seek(state.cur + steps); }
    if (state.cur >= nTicks - 1) { setPlaying(false); return; }
  }
  state.last = ts; requestAnimationFrame(frame);
}
slider.addEventListener("input", function () { seek(parseInt(slider.value, 10)); });
playBtn.addEventListener("click", function () { setPlaying(!state.playing); });
document.getElementById("back").addEventListener("click", function () { seek(state.cur - 1); });
document.getElementById("fwd").addEventListener("click", function () { seek(state.cur + 1); });
document.getElementById("first").addEventListener("click", function () { seek(0); });
document.getElementById("last").addEventListener("click", function () { seek(nTicks - 1); });
const speedSel = document.getElementById("speed");
speedSel.addEventListener("change", function () { state.speed = parseFloat(speedSel.value); });
function bumpSpeed(d) { const k = Math.max(0, Math.min(speedSel.options.length - 1, speedSel.selectedIndex + d)); speedSel.selectedIndex = k; state.speed = parseFloat(speedSel.value); }
document.addEventListener("keydown", function (ev) {
  if (ev.target && ev.target.tagName === "SELECT") return;
  const big = ev.shiftKey ? 10 : 1;
  if (ev.key === " ") { setPlaying(!state.playing); ev.preventDefault(); }
  else if (ev.key === "ArrowRight") { seek(state.cur + big); ev.preventDefault(); }
  else if (ev.key === "ArrowLeft") { seek(state.cur - big); ev.preventDefault(); }
  else if (ev.key === "Home") { seek(0); ev.preventDefault(); }
  else if (ev.key === "End") { seek(nTicks - 1); ev.preventDefault(); }
  else if (ev.key === "+" || ev.key === "=") bumpSpeed(1);
  else if (ev.key === "-") bumpSpeed(-1);
});
render();
window.bayesarbReplay = { seek: seek, tick: function () { return state.cur; }, ticks: nTicks, play: function () { setPlaying(true); } };
document.body.dataset.ready = "1";
})();
</script>
</body>
</html>
"""
