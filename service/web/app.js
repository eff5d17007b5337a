// syncpin web app: plain JavaScript and SVG, no framework, no build step. It calls the public /v1 API of the
// service that serves it (same origin) and draws everything itself. Sections: network input and parsing
// (edge list, Matrix Market, GraphML), analysis (POST /v1/analyses), pattern choice (orbits, given clusters,
// the catalogue of POST /v1/patterns), MSF (POST /v1/msf), a verification sweep (POST /v1/simulations, then
// its text/event-stream read with fetch so that an API key can be sent), and downloads.
"use strict";

// One colour per cluster, cycled; the same list as syncpin.plot.CLUSTER_COLOURS.
const CLUSTER_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
  "#bcbd22", "#7f7f7f"];
const X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]];  // Lorenz, x drives y (paper Sec. IV)
const MAX_DRAWN_NODES = 300;  // above this the network is drawn as its cluster graph (the quotient)
const FLOOR = 1e-12;          // errors below this are drawn at it (a log axis cannot show 0)
const SVG_NS = "http://www.w3.org/2000/svg";

const $ = (sel) => document.querySelector(sel);
const state = { network: null, analysis: null, job: null, points: [], result: null, msf: null, abort: null };

function colour(k) { return CLUSTER_COLOURS[k % CLUSTER_COLOURS.length]; }

// Numbers as the paper prints them: 4 significant digits, no trailing zeros.
function fmt(x) {
  if (x === null || x === undefined) return "—";
  if (typeof x !== "number") return String(x);
  if (x === 0) return "0";
  const a = Math.abs(x);
  if (a >= 1e5 || a < 1e-3) return x.toExponential(2);
  return String(Number(x.toPrecision(4)));
}

function setStatus(id, text, error = false) {
  const el = $(id);
  el.textContent = text;
  el.classList.toggle("error", error);
}

// ------------------------------------------------------------------------------------------------- API

function headers(json = true) {
  const h = {};
  if (json) h["content-type"] = "application/json";
  const key = $("#api-key").value.trim();
  if (key) h["authorization"] = "Bearer " + key;
  return h;
}

async function api(path, body, method) {
  const res = await fetch(path, {
    method: method || (body === undefined ? "GET" : "POST"), headers: headers(body !== undefined),
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await res.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch (e) { data = text; }
  if (!res.ok) throw new Error(describeError(res.status, data));
  return data;
}

function describeError(status, data) {
  const detail = data && data.detail;
  if (Array.isArray(detail)) return `${status}: ` + detail.map((d) => `${(d.loc || []).join(".")}: ${d.msg}`).join("; ");
  return `${status}: ${typeof detail === "string" ? detail : JSON.stringify(data)}`;
}

// --------------------------------------------------------------------------------------- network input

// Edge list: 'i j [w]' per line, 0-based, '#' or '%' comments; a comment 'n=15' fixes the node count.
function parseEdgeList(text) {
  const edges = [];
  let n = 0, declared = null;
  text.split(/\r?\n/).forEach((line, k) => {
    const m = line.match(/^\s*[#%].*\bn=(\d+)/);
    if (m) declared = parseInt(m[1], 10);
    const body = line.replace(/[#%].*$/, "").trim();
    if (!body) return;
    const parts = body.split(/[\s,;]+/);
    if (parts.length < 2) throw new Error(`line ${k + 1}: expected 'i j [weight]', got '${body}'`);
    const i = Number(parts[0]), j = Number(parts[1]), w = parts.length > 2 ? Number(parts[2]) : 1;
    if (!Number.isInteger(i) || !Number.isInteger(j) || i < 0 || j < 0 || !(w > 0))
      throw new Error(`line ${k + 1}: node ids must be integers >= 0 and the weight > 0: '${body}'`);
    edges.push([i, j, w]);
    n = Math.max(n, i + 1, j + 1);
  });
  if (!edges.length) throw new Error("no edges found");
  return { num_nodes: Math.max(n, declared || 0), edges };
}

// Matrix Market coordinate format (1-based); 'symmetric' stores one triangle, 'general' may store both
// (i, j) and (j, i): each undirected pair is kept once, the diagonal dropped (W's diagonal is implied).
function parseMatrixMarket(text) {
  const lines = text.split(/\r?\n/);
  const head = (lines[0] || "").toLowerCase();
  if (!head.startsWith("%%matrixmarket") || !head.includes("coordinate"))
    throw new Error("Matrix Market: only the 'coordinate' format is read");
  const pattern = head.includes("pattern");
  let k = 1;
  while (k < lines.length && (lines[k].startsWith("%") || !lines[k].trim())) k++;
  const [rows, cols] = lines[k].trim().split(/\s+/).map(Number);
  if (rows !== cols) throw new Error(`Matrix Market: the matrix must be square, got ${rows} x ${cols}`);
  const seen = new Map();
  for (k++; k < lines.length; k++) {
    const t = lines[k].trim();
    if (!t || t.startsWith("%")) continue;
    const p = t.split(/\s+/);
    let i = Number(p[0]) - 1, j = Number(p[1]) - 1;
    const w = pattern || p.length < 3 ? 1 : Math.abs(Number(p[2]));
    if (i === j || !(w > 0)) continue;
    if (i > j) [i, j] = [j, i];
    seen.set(i * rows + j, [i, j, w]);
  }
  return { num_nodes: rows, edges: [...seen.values()] };
}

// GraphML: nodes in document order get ids 0.., edges read their 'weight' data key when declared.
function parseGraphML(text) {
  const doc = new DOMParser().parseFromString(text, "application/xml");
  if (doc.getElementsByTagName("parsererror").length) throw new Error("GraphML: not well-formed XML");
  let weightKey = null;
  for (const key of doc.getElementsByTagName("key")) {
    if ((key.getAttribute("attr.name") || "").toLowerCase() === "weight" && key.getAttribute("for") !== "node")
      weightKey = key.getAttribute("id");
  }
  const ids = new Map();
  for (const node of doc.getElementsByTagName("node")) ids.set(node.getAttribute("id"), ids.size);
  const seen = new Map();
  for (const e of doc.getElementsByTagName("edge")) {
    let i = ids.get(e.getAttribute("source")), j = ids.get(e.getAttribute("target"));
    if (i === undefined || j === undefined) throw new Error(`GraphML: edge to an undeclared node`);
    let w = 1;
    for (const d of e.getElementsByTagName("data")) if (d.getAttribute("key") === weightKey) w = Number(d.textContent);
    if (i === j) continue;
    if (i > j) [i, j] = [j, i];
    seen.set(i * ids.size + j, [i, j, w]);
  }
  return { num_nodes: ids.size, edges: [...seen.values()] };
}

function parseNetwork(text, filename = "") {
  const name = filename.toLowerCase();
  if (name.endsWith(".mtx") || text.startsWith("%%MatrixMarket")) return parseMatrixMarket(text);
  if (name.endsWith(".graphml") || name.endsWith(".xml") || /^\s*<\?xml|<graphml/.test(text)) return parseGraphML(text);
  return parseEdgeList(text);
}

function edgesText(net) {
  return `# n=${net.num_nodes}\n` + net.edges.map((e) => (e[2] === 1 ? `${e[0]} ${e[1]}` : `${e[0]} ${e[1]} ${e[2]}`)).join("\n");
}

// --------------------------------------------------------------------------------------------- SVG kit

function el(tag, attrs, parent) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function text(parent, x, y, s, attrs = {}) {
  const t = el("text", { x, y, "font-size": 11, "font-family": "sans-serif", fill: "#333", ...attrs }, parent);
  t.textContent = s;
  return t;
}

function clear(svg) {
  while (svg.firstChild) svg.removeChild(svg.firstChild);
  el("rect", { x: 0, y: 0, width: svg.getAttribute("width"), height: svg.getAttribute("height"), fill: "#fff" }, svg);
}

function niceTicks(lo, hi, count = 6) {
  if (!(hi > lo)) return [lo];
  const step0 = (hi - lo) / count, mag = Math.pow(10, Math.floor(Math.log10(step0)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= step0);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Number(v.toPrecision(12)));
  return out;
}

// A line chart: series [{label, colour, dash, points: [[x, y]]}], vertical lines [{x, label, colour}],
// shaded x bands [[lo, hi]], a log or linear y axis.
function lineChart(svg, opts) {
  clear(svg);
  const W = +svg.getAttribute("width"), H = +svg.getAttribute("height");
  const m = { l: 62, r: 150, t: 22, b: 40 };
  const all = opts.series.flatMap((s) => s.points).filter((p) => Number.isFinite(p[1]));
  let [x0, x1] = opts.xdomain || [Math.min(...all.map((p) => p[0])), Math.max(...all.map((p) => p[0]))];
  (opts.vlines || []).forEach((v) => { if (!opts.xdomain) { x0 = Math.min(x0, v.x); x1 = Math.max(x1, v.x); } });
  if (!Number.isFinite(x0)) { x0 = 0; x1 = 1; }
  if (x1 === x0) { x1 = x0 + 1; }
  const ys = all.map((p) => (opts.logy ? Math.log10(Math.max(p[1], FLOOR)) : p[1]));
  let y0 = ys.length ? Math.min(...ys) : 0, y1 = ys.length ? Math.max(...ys) : 1;
  if (opts.ydomain) [y0, y1] = opts.ydomain;
  if (opts.logy) { y0 = Math.floor(y0); y1 = Math.ceil(y1); }
  if (y1 === y0) { y1 = y0 + 1; }
  const pad = opts.logy ? 0 : (y1 - y0) * 0.05;
  y0 -= pad; y1 += pad;
  const X = (x) => m.l + (x - x0) / (x1 - x0) * (W - m.l - m.r);
  const Y = (y) => H - m.b - ((opts.logy ? Math.log10(Math.max(y, FLOOR)) : y) - y0) / (y1 - y0) * (H - m.t - m.b);
  const Yraw = (v) => H - m.b - (v - y0) / (y1 - y0) * (H - m.t - m.b);
  (opts.bands || []).forEach(([lo, hi]) => {
    const a = X(Math.max(lo, x0)), b = X(hi === null ? x1 : Math.min(hi, x1));
    if (b > a) el("rect", { x: a, y: m.t, width: b - a, height: H - m.t - m.b, fill: "#2ca02c", "fill-opacity": 0.15 }, svg);
  });
  el("rect", { x: m.l, y: m.t, width: W - m.l - m.r, height: H - m.t - m.b, fill: "none", stroke: "#999" }, svg);
  niceTicks(x0, x1).forEach((t) => {
    el("line", { x1: X(t), x2: X(t), y1: H - m.b, y2: H - m.b + 4, stroke: "#666" }, svg);
    text(svg, X(t), H - m.b + 15, fmt(t), { "text-anchor": "middle" });
  });
  const yt = opts.logy ? Array.from({ length: y1 - y0 + 1 }, (_, k) => y0 + k).filter((v, k, a) => a.length < 9 || k % 2 === 0)
    : niceTicks(y0, y1, 5);
  yt.forEach((t) => {
    el("line", { x1: m.l - 4, x2: m.l, y1: Yraw(t), y2: Yraw(t), stroke: "#666" }, svg);
    text(svg, m.l - 6, Yraw(t) + 4, opts.logy ? `1e${t}` : fmt(t), { "text-anchor": "end" });
  });
  if (opts.zero && y0 < 0 && y1 > 0) el("line", { x1: m.l, x2: W - m.r, y1: Yraw(0), y2: Yraw(0), stroke: "#000" }, svg);
  text(svg, (m.l + W - m.r) / 2, H - 6, opts.xlabel || "", { "text-anchor": "middle", "font-size": 12 });
  text(svg, 14, (m.t + H - m.b) / 2, opts.ylabel || "", { "text-anchor": "middle", "font-size": 12,
    transform: `rotate(-90 14 ${(m.t + H - m.b) / 2})` });
  if (opts.title) text(svg, m.l, 14, opts.title, { "font-size": 12, "font-weight": "bold" });
  (opts.vlines || []).forEach((v, k) => {
    if (v.x < x0 || v.x > x1) return;
    el("line", { x1: X(v.x), x2: X(v.x), y1: m.t, y2: H - m.b, stroke: v.colour, "stroke-dasharray": "6 3", "stroke-width": 1.3 }, svg);
    text(svg, X(v.x) + 3, m.t + 12 + 12 * (k % 6), v.label, { fill: v.colour, "font-size": 10 });
  });
  const legend = el("g", {}, svg);
  opts.series.forEach((s, k) => {
    const pts = s.points.filter((p) => Number.isFinite(p[1])).sort((a, b) => a[0] - b[0]);
    if (!pts.length) return;
    const d = pts.map((p, i) => `${i ? "L" : "M"}${X(p[0]).toFixed(1)},${Y(p[1]).toFixed(1)}`).join("");
    el("path", { d, fill: "none", stroke: s.colour, "stroke-width": 1.6, "stroke-dasharray": s.dash || "none" }, svg);
    if (s.markers) pts.forEach((p) => el("circle", { cx: X(p[0]), cy: Y(p[1]), r: 2.5, fill: s.colour }, svg));
    const ly = m.t + 6 + 14 * k;
    el("line", { x1: W - m.r + 10, x2: W - m.r + 34, y1: ly, y2: ly, stroke: s.colour, "stroke-width": 2,
      "stroke-dasharray": s.dash || "none" }, legend);
    text(legend, W - m.r + 38, ly + 4, s.label);
  });
}

// ---------------------------------------------------------------------------------------------- analysis

function stability() {
  const sc = parseFloat($("#sigma-c").value);
  return sc > 0 ? { sigma_c: sc } : null;
}

function epsilon() {
  const e = parseFloat($("#epsilon").value);
  return e > 0 ? e : null;
}

function patternChoice() {
  const kind = document.querySelector("input[name=pkind]:checked").value;
  if (kind === "orbits") return { kind: "orbits" };
  const clusters = $("#given").value.split("|").map((c) => c.split(/[\s,]+/).filter(Boolean).map(Number));
  return { kind: "clusters", clusters };
}

function readNetwork() {
  const net = parseNetwork($("#edges").value);
  state.network = net;
  return net;
}

async function analyse() {
  setStatus("#status", "analysing…");
  try {
    const net = readNetwork();
    const body = { network: net, pattern: patternChoice() };
    if (stability()) body.stability = stability();
    if (epsilon()) body.epsilon = epsilon();
    const a = await api("/v1/analyses", body);
    state.analysis = a;
    showAnalysis(a);
    setStatus("#status", `analysed: ${a.num_nodes} nodes, ${a.num_edges} edges`);
  } catch (e) {
    setStatus("#status", String(e.message || e), true);
  }
}

function showAnalysis(a) {
  const rows = [
    ["nodes / edges", `${a.num_nodes} / ${a.num_edges}`],
    ["|Aut|", a.symmetry.group_order, "aut"],
    ["clusters (controllers)", `${a.clusters.length} (${a.pattern_kind || "pattern"})`],
    ["η_induce (eq. 12)", fmt(a.eta_induce), "eta-induce"],
    ["η_control (eq. 13)", fmt(a.eta_control), "eta-control"],
    ["ε window (Sec. III)", a.epsilon_window ? `(${fmt(a.epsilon_window[0])}, ${a.epsilon_window[1] === null ? "∞" : fmt(a.epsilon_window[1])})` : "—", "eps-window"],
    ["λ_min / |λˢ₂|", `${fmt(a.lambda_min)} / ${fmt(a.lambda_s2)}`],
    ["structurally stable", a.structurally_stable === null ? "—" : a.structurally_stable ? "yes" : "no"],
  ];
  const table = $("#summary");
  table.innerHTML = "";
  rows.forEach(([k, v, id]) => {
    const tr = table.insertRow();
    tr.insertCell().textContent = k;
    const td = tr.insertCell();
    td.textContent = v;
    if (id) td.id = id;
  });
  $("#reasons").textContent = Object.entries(a.reasons || {}).map(([k, v]) => `${k}: ${v}`).join(" · ");
  const eta = new Map((a.cluster_thresholds || []).map((c) => [c.cluster, c.eta]));
  const box = $("#clusters");
  box.innerHTML = "";
  a.clusters.slice(0, 200).forEach((c, k) => {
    const div = document.createElement("div");
    div.className = "cluster";
    const chip = document.createElement("span");
    chip.className = "chip";
    chip.style.background = colour(k);
    div.appendChild(chip);
    const nodes = c.length > 12 ? c.slice(0, 12).join(", ") + `, … (${c.length})` : c.join(", ");
    div.appendChild(document.createTextNode(`${k}: {${nodes}}` + (eta.has(k) ? `  η (eq. 29) ${fmt(eta.get(k))}` : "")));
    box.appendChild(div);
  });
  if (a.clusters.length > 200) box.appendChild(document.createTextNode(`… ${a.clusters.length - 200} more`));
  drawGraph(a);
  drawHeatmap(a);
  drawSpectra(a);
  drawSweep();
}

// A force layout (spring embedder with repulsion, a few hundred steps, deterministic start on a circle).
function forceLayout(n, links, W, H, steps = 300) {
  const pos = Array.from({ length: n }, (_, i) => [W / 2 + 0.35 * W * Math.cos(2 * Math.PI * i / n),
    H / 2 + 0.35 * H * Math.sin(2 * Math.PI * i / n)]);
  const k = Math.sqrt(W * H / Math.max(n, 1)) * 0.6;
  for (let s = 0; s < steps; s++) {
    const disp = pos.map(() => [0, 0]);
    for (let i = 0; i < n; i++) for (let j = i + 1; j < n; j++) {
      const dx = pos[i][0] - pos[j][0], dy = pos[i][1] - pos[j][1], d2 = dx * dx + dy * dy + 0.01;
      const f = k * k / d2;
      disp[i][0] += dx * f; disp[i][1] += dy * f; disp[j][0] -= dx * f; disp[j][1] -= dy * f;
    }
    links.forEach(([i, j]) => {
      const dx = pos[i][0] - pos[j][0], dy = pos[i][1] - pos[j][1], d = Math.sqrt(dx * dx + dy * dy) + 0.01;
      const f = d / k;
      disp[i][0] -= dx * f; disp[i][1] -= dy * f; disp[j][0] += dx * f; disp[j][1] += dy * f;
    });
    const t = 0.1 * W * (1 - s / steps) + 0.5;
    pos.forEach((p, i) => {
      const [dx, dy] = disp[i], d = Math.sqrt(dx * dx + dy * dy) + 1e-9;
      p[0] = Math.min(W - 15, Math.max(15, p[0] + dx / d * Math.min(d, t)));
      p[1] = Math.min(H - 15, Math.max(15, p[1] + dy / d * Math.min(d, t)));
    });
  }
  // fill the drawing area: the repulsion rarely spreads the nodes to the borders by itself
  const xs = pos.map((p) => p[0]), ys = pos.map((p) => p[1]);
  const [ax, bx, ay, by] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  return pos.map(([x, y]) => [bx > ax ? 20 + (x - ax) / (bx - ax) * (W - 40) : W / 2,
    by > ay ? 20 + (y - ay) / (by - ay) * (H - 40) : H / 2]);
}

function drawGraph(a) {
  const svg = $("#graph");
  clear(svg);
  const W = +svg.getAttribute("width"), H = +svg.getAttribute("height");
  const quotient = a.num_nodes > MAX_DRAWN_NODES;
  $("#graph-title").textContent = quotient ? `Cluster graph (quotient: ${a.clusters.length} clusters of ${a.num_nodes} nodes)`
    : "Network (coloured by cluster)";
  let n, links, colourOf, radius, labelOf;
  if (quotient) {
    n = Math.min(a.clusters.length, MAX_DRAWN_NODES);
    links = (a.control_links || []).filter(([l, m]) => l < n && m < n && l < m).map(([l, m]) => [l, m]);
    colourOf = (i) => colour(i);
    radius = (i) => 3 + 2 * Math.sqrt(a.clusters[i].length);
    labelOf = (i) => `cluster ${i}: ${a.clusters[i].length} nodes`;
  } else {
    const member = new Array(a.num_nodes).fill(0);
    a.clusters.forEach((c, k) => c.forEach((i) => { member[i] = k; }));
    n = a.num_nodes;
    links = state.network.edges.map((e) => [e[0], e[1]]);
    colourOf = (i) => colour(member[i]);
    radius = () => (n > 60 ? 4 : 8);
    labelOf = (i) => `node ${i}, cluster ${member[i]}`;
  }
  const pos = forceLayout(n, links, W, H, n > 150 ? 150 : 300);
  links.forEach(([i, j]) => el("line", { x1: pos[i][0], y1: pos[i][1], x2: pos[j][0], y2: pos[j][1], stroke: "#bbb" }, svg));
  pos.forEach((p, i) => {
    const c = el("circle", { cx: p[0], cy: p[1], r: radius(i), fill: colourOf(i), stroke: "#333", "stroke-width": 0.5 }, svg);
    el("title", {}, c).textContent = labelOf(i);
    if (!quotient && n <= 40) text(svg, p[0], p[1] + 3.5, String(i), { "text-anchor": "middle", fill: "#fff", "font-size": 9 });
  });
}

function drawHeatmap(a) {
  const svg = $("#heatmap");
  clear(svg);
  const C = a.control_matrix;
  if (!C || C.length > 80) {
    text(svg, 10, 20, C ? `C is ${C.length} x ${C.length}: too large to draw` : "C is not sent for this many clusters");
    return;
  }
  const M = C.length, W = +svg.getAttribute("width"), H = +svg.getAttribute("height");
  const side = Math.min(W - 120, H - 30), cell = side / M, x0 = 30, y0 = 10;
  const vmax = Math.max(...C.flat().map(Math.abs), 1e-12);
  C.forEach((row, l) => row.forEach((v, m) => {
    const t = Math.min(1, Math.abs(v) / vmax);
    const fill = v >= 0 ? `rgb(${255 - 200 * t},${255 - 120 * t},255)` : `rgb(255,${255 - 200 * t},${255 - 200 * t})`;
    const r = el("rect", { x: x0 + m * cell, y: y0 + l * cell, width: cell, height: cell, fill, stroke: "#fff", "stroke-width": 0.5 }, svg);
    el("title", {}, r).textContent = `c[${l}][${m}] = ${fmt(v)}`;
    if (M <= 8) text(svg, x0 + (m + 0.5) * cell, y0 + (l + 0.5) * cell + 4, fmt(v), { "text-anchor": "middle" });
  }));
  if (M <= 30) for (let k = 0; k < M; k++) {
    text(svg, x0 - 4, y0 + (k + 0.5) * cell + 4, String(k), { "text-anchor": "end", fill: colour(k) });
    text(svg, x0 + (k + 0.5) * cell, y0 + side + 12, String(k), { "text-anchor": "middle", fill: colour(k) });
  }
  text(svg, x0 + side + 10, y0 + 14, "red: < 0 (diagonal)");
  text(svg, x0 + side + 10, y0 + 30, "blue: > 0 (links)");
  text(svg, x0 + side + 10, y0 + 46, `max |c| ${fmt(vmax)}`);
}

function drawSpectra(a) {
  const svg = $("#spectra");
  clear(svg);
  const W = +svg.getAttribute("width"), H = +svg.getAttribute("height");
  const rows = a.transverse_blocks.map((b, k) => ({ label: `B block ${k} {${b.clusters.join(",")}}`, values: b.eigenvalues,
    colour: colour(b.clusters[0] || 0) }));
  rows.push({ label: "D (synchronous)", values: a.synchronous_eigenvalues, colour: "#000" });
  const shown = rows.slice(-12);
  const all = shown.flatMap((r) => r.values);
  let x0 = Math.min(0, ...all), x1 = Math.max(0, ...all);
  if (x1 === x0) x1 = x0 + 1;
  const m = { l: 150, r: 15, t: 15, b: 35 };
  const X = (x) => m.l + (x - x0) / (x1 - x0) * (W - m.l - m.r);
  const rowH = (H - m.t - m.b) / shown.length;
  shown.forEach((r, k) => {
    const y = m.t + (k + 0.5) * rowH;
    text(svg, m.l - 6, y + 4, r.label.length > 24 ? r.label.slice(0, 23) + "…}" : r.label, { "text-anchor": "end" });
    el("line", { x1: m.l, x2: W - m.r, y1: y, y2: y, stroke: "#eee" }, svg);
    r.values.slice(0, 2000).forEach((v) => {
      const c = el("circle", { cx: X(v), cy: y, r: 3.5, fill: r.colour, "fill-opacity": 0.75 }, svg);
      el("title", {}, c).textContent = fmt(v);
    });
  });
  if (a.lambda_min !== null && a.lambda_min !== undefined) {
    el("line", { x1: X(-a.lambda_min), x2: X(-a.lambda_min), y1: m.t, y2: H - m.b, stroke: "#d62728", "stroke-dasharray": "4 3" }, svg);
    text(svg, X(-a.lambda_min) + 3, H - m.b - 4, `−λ_min`, { fill: "#d62728" });
  }
  niceTicks(x0, x1).forEach((t) => text(svg, X(t), H - m.b + 15, fmt(t), { "text-anchor": "middle" }));
  text(svg, (m.l + W) / 2, H - 5, "eigenvalue", { "text-anchor": "middle" });
}

// ------------------------------------------------------------------------------------------------ patterns

async function catalogue() {
  const box = $("#catalogue");
  box.textContent = "loading the catalogue…";
  try {
    const body = { network: readNetwork(), limit: 8 };
    if (stability()) body.stability = stability();
    if (epsilon()) body.epsilon = epsilon();
    const page = await api("/v1/patterns", body);
    box.innerHTML = "";
    const head = document.createElement("div");
    head.textContent = `|Aut| = ${page.group_order}: ${page.num_factors} factor(s); click a pattern to use it`
      + " (nodes outside the factor's support stay clusters of their own)";
    box.appendChild(head);
    page.factors.forEach((f) => {
      const h = document.createElement("h3");
      h.textContent = `factor ${f.index}: order ${f.order} on {${f.support.join(", ")}}; ${f.num_patterns || "?"} patterns`;
      box.appendChild(h);
      f.patterns.forEach((p) => {
        const row = document.createElement("div");
        row.className = "pattern-row";
        row.textContent = `${p.num_controllers} ctrl  η_induce ${fmt(p.eta_induce)}  η_control ${fmt(p.eta_control)}  `
          + p.clusters.map((c) => `{${c.join(",")}}`).join(" ");
        row.addEventListener("click", () => {
          document.querySelectorAll(".pattern-row.chosen").forEach((r) => r.classList.remove("chosen"));
          row.classList.add("chosen");
          const inside = new Set(p.clusters.flat());
          const clusters = p.clusters.concat(Array.from({ length: page.num_nodes }, (_, i) => i)
            .filter((i) => !inside.has(i)).map((i) => [i]));
          $("#given").value = clusters.map((c) => c.join(",")).join("|");
          document.querySelector("input[name=pkind][value=clusters]").checked = true;
          analyse();
        });
        box.appendChild(row);
      });
    });
  } catch (e) {
    box.textContent = String(e.message || e);
  }
}

// ------------------------------------------------------------------------------------------------------ MSF

async function computeMSF() {
  setStatus("#msf-status", "computing Λ(σ)… (this integrates the variational equation at every σ)");
  try {
    const body = { model: { name: "lorenz" }, coupling: X_TO_Y,
      sigma_range: [parseFloat($("#msf-from").value), parseFloat($("#msf-to").value)],
      num_points: parseInt($("#msf-num").value, 10), t_transient: 50, t_measure: 300 };
    state.msf = await api("/v1/msf", body);
    drawMSF();
    $("#msf-use").disabled = state.msf.sigma_c === null;
    setStatus("#msf-status", `σ_c = ${fmt(state.msf.sigma_c)}; stable: ` + (state.msf.stable_intervals.map(
      ([lo, hi]) => `(${fmt(lo)}, ${hi === null ? "∞" : fmt(hi)})`).join(", ") || "none"));
  } catch (e) {
    setStatus("#msf-status", String(e.message || e), true);
  }
}

function drawMSF() {
  const r = state.msf;
  if (!r) return;
  const pts = r.sigma.map((s, k) => [s, r.exponent[k]]);
  lineChart($("#msf"), {
    series: [{ label: "Λ(σ)", colour: "#1f77b4", points: pts, markers: true },
      { label: "Λ ± stderr", colour: "#9cc3e6", dash: "2 2", points: r.sigma.map((s, k) => [s, r.exponent[k] + r.stderr[k]]) }],
    bands: r.stable_intervals, zero: true,
    vlines: r.sigma_c === null ? [] : [{ x: r.sigma_c, label: `σ_c ${fmt(r.sigma_c)}`, colour: "#d62728" }],
    xlabel: "σ", ylabel: "Λ (largest transverse Lyapunov exponent)", title: "master stability function, stable intervals shaded",
  });
}

// ---------------------------------------------------------------------------------------------------- sweep

function linspace(a, b, n) {
  if (n <= 1) return [a];
  return Array.from({ length: n }, (_, k) => Number((a + (b - a) * k / (n - 1)).toPrecision(12)));
}

async function runSweep() {
  if (state.abort) state.abort.abort();
  setStatus("#sweep-status", "queueing…");
  state.points = [];
  state.result = null;
  $("#measured").textContent = "";
  try {
    const net = readNetwork();
    const param = $("#sweep-param").value;
    const values = linspace(parseFloat($("#sweep-from").value), parseFloat($("#sweep-to").value),
      parseInt($("#sweep-num").value, 10));
    const body = { network: net, pattern: patternChoice(), model: { name: "lorenz" }, coupling: X_TO_Y,
      epsilon: epsilon() || 1, sweep: { parameter: param, values },
      t_transient: parseFloat($("#t-transient").value), t_measure: parseFloat($("#t-measure").value) };
    if (param === "eta") body.control = { eta: 0 };
    if (stability()) body.stability = stability();
    const job = await api("/v1/simulations", body);
    state.job = { id: job.id, parameter: param, total: values.length, events: job.links.events };
    $("#cancel").disabled = false;
    drawSweep();
    await follow(job.links.events);
  } catch (e) {
    if (e.name !== "AbortError") setStatus("#sweep-status", String(e.message || e), true);
  } finally {
    $("#cancel").disabled = true;
  }
}

// The job's text/event-stream, read with fetch (EventSource cannot send an API key). Reconnects with
// Last-Event-ID after a dropped connection, as EventSource would.
async function follow(url) {
  let last = null, ended = false;
  while (!ended) {
    const ctrl = new AbortController();
    state.abort = ctrl;
    const h = headers(false);
    h.accept = "text/event-stream";
    if (last) h["last-event-id"] = last;
    const res = await fetch(url, { headers: h, signal: ctrl.signal });
    if (!res.ok) throw new Error(describeError(res.status, await res.json().catch(() => null)));
    const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
    let buf = "";
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      buf += value;
      let cut;
      while ((cut = buf.search(/\r?\n\r?\n/)) >= 0) {
        const block = buf.slice(0, cut);
        buf = buf.slice(cut).replace(/^\r?\n\r?\n/, "");
        const ev = { event: "message", data: "" };
        block.split(/\r?\n/).forEach((line) => {
          const i = line.indexOf(":");
          if (i <= 0) return;
          const k = line.slice(0, i), v = line.slice(i + 1).replace(/^ /, "");
          if (k === "event") ev.event = v;
          else if (k === "data") ev.data += v;
          else if (k === "id") last = v;
        });
        if (ev.data) ended = onEvent(ev.event, JSON.parse(ev.data)) || ended;
      }
    }
    if (!ended) await new Promise((r) => setTimeout(r, 500));
  }
}

function onEvent(type, data) {
  if (type === "point") {
    state.points.push(data);
    setStatus("#sweep-status", `job ${state.job.id.slice(0, 10)}: ${state.points.length} of ${state.job.total} points`);
    $("#sweep-status").dataset.points = String(state.points.length);
    drawSweep();
  } else if (type === "result") {
    state.result = data;
    drawSweep();
    showMeasured(data);
  } else if (type === "error") {
    setStatus("#sweep-status", `error: ${data.message}`, true);
  } else if (type === "end") {
    if (data.status !== "failed")
      setStatus("#sweep-status", `job ${state.job.id.slice(0, 10)}: ${data.status}, ${state.points.length} points`);
    return true;
  }
  return false;
}

function showMeasured(r) {
  const m = r.measured || {}, p = r.predicted || {};
  const names = r.parameter === "epsilon" ? [["ε window", "epsilon_window"]] : [["η_induce", "eta_induce"], ["η_control", "eta_control"]];
  $("#measured").textContent = names.map(([label, k]) => {
    const show = (v) => (Array.isArray(v) ? `(${v.map(fmt).join(", ")})` : fmt(v));
    return `${label}: measured ${show(m[k])}, predicted ${show(p[k])}`;
  }).join(" · ");
}

function predictedLines(parameter) {
  const lines = [];
  const src = (state.result && state.result.predicted) || null;
  const a = state.analysis;
  if (parameter === "eta") {
    const induce = src ? src.eta_induce : a && a.eta_induce, control = src ? src.eta_control : a && a.eta_control;
    if (induce !== null && induce !== undefined) lines.push({ x: induce, label: `η_induce ${fmt(induce)}`, colour: "#000" });
    if (control !== null && control !== undefined) lines.push({ x: control, label: `η_control ${fmt(control)}`, colour: "#555" });
    const per = src && src.cluster_eta ? src.cluster_eta.map((eta, cluster) => ({ cluster, eta }))
      : (a ? a.cluster_thresholds : []);
    per.forEach((c) => { if (c.eta !== null) lines.push({ x: c.eta, label: `η ${c.cluster} ${fmt(c.eta)}`, colour: colour(c.cluster) }); });
  } else {
    const w = src ? src.epsilon_window : a && a.epsilon_window;
    (w || []).forEach((v, k) => { if (v !== null) lines.push({ x: v, label: `ε${k + 1} ${fmt(v)}`, colour: "#000" }); });
  }
  return lines;
}

function drawSweep() {
  const param = state.job ? state.job.parameter : $("#sweep-param").value;
  const clusters = state.analysis ? state.analysis.clusters : [];
  const series = [];
  const byValue = new Map();
  state.points.forEach((p) => { if (!byValue.has(p.value)) byValue.set(p.value, []); byValue.get(p.value).push(p); });
  const mean = (list, name, k) => {
    const v = list.map((p) => (p[name] ? p[name][k] : null)).filter((x) => x !== null && x !== undefined);
    return v.length ? v.reduce((s, x) => s + x, 0) / v.length : NaN;
  };
  clusters.forEach((c, k) => {
    if (c.length < 2) return;
    const cl = [], ct = [];
    byValue.forEach((list, x) => { cl.push([x, mean(list, "cluster_errors", k)]); ct.push([x, mean(list, "controller_errors", k)]); });
    series.push({ label: `cluster ${k}`, colour: colour(k), points: cl, markers: true });
    if (ct.some((p) => Number.isFinite(p[1]))) series.push({ label: `controller ${k}`, colour: colour(k), dash: "5 3", points: ct });
  });
  const vals = linspace(parseFloat($("#sweep-from").value), parseFloat($("#sweep-to").value), 2);
  lineChart($("#sweep"), {
    series, logy: true, vlines: predictedLines(param), xdomain: state.job ? undefined : vals,
    xlabel: param === "eta" ? "η (pinning strength)" : "ε (coupling strength)", ylabel: "time-averaged error",
    title: "cluster (solid) and controller (dashed) errors; predicted thresholds dashed vertical (cf. Fig. 3(d), 4(d))",
  });
}

async function cancelSweep() {
  if (!state.job) return;
  try { await api(`/v1/simulations/${state.job.id}`, undefined, "DELETE"); } catch (e) { setStatus("#sweep-status", String(e.message || e), true); }
}

// ------------------------------------------------------------------------------------------------ downloads

function save(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

function svgText(svg) {
  const copy = svg.cloneNode(true);
  copy.setAttribute("xmlns", SVG_NS);
  return new XMLSerializer().serializeToString(copy);
}

function savePNG(svg, name) {
  const img = new Image();
  const url = URL.createObjectURL(new Blob([svgText(svg)], { type: "image/svg+xml" }));
  img.onload = () => {
    const canvas = document.createElement("canvas");
    canvas.width = 2 * +svg.getAttribute("width");
    canvas.height = 2 * +svg.getAttribute("height");
    const ctx = canvas.getContext("2d");
    ctx.scale(2, 2);
    ctx.drawImage(img, 0, 0);
    URL.revokeObjectURL(url);
    canvas.toBlob((b) => save(b, name), "image/png");
  };
  img.src = url;
}

async function saveCSV() {
  if (!state.job) { setStatus("#sweep-status", "run a sweep first", true); return; }
  const res = await fetch(`/v1/simulations/${state.job.id}/points.csv`, { headers: headers(false) });
  if (!res.ok) { setStatus("#sweep-status", describeError(res.status, await res.json().catch(() => null)), true); return; }
  save(await res.blob(), `syncpin-${state.job.id}-points.csv`);
}

function saveJSON() {
  const out = { network: state.network, analysis: state.analysis, msf: state.msf,
    simulation: state.job ? { id: state.job.id, parameter: state.job.parameter, points: state.points, result: state.result } : null };
  save(new Blob([JSON.stringify(out, null, 2)], { type: "application/json" }), "syncpin.json");
}

// -------------------------------------------------------------------------------------------------- start

async function loadExample(name) {
  setStatus("#status", `loading example ${name}…`);
  const ex = await api(`/app/examples/${encodeURIComponent(name)}`);
  $("#example").value = name;
  $("#edges").value = edgesText(ex.network);
  $("#sigma-c").value = ex.sigma_c;
  $("#epsilon").value = ex.epsilon;
  if (ex.pattern.kind === "clusters") {
    $("#given").value = ex.pattern.clusters.map((c) => c.join(",")).join("|");
    document.querySelector("input[name=pkind][value=clusters]").checked = true;
  } else {
    document.querySelector("input[name=pkind][value=orbits]").checked = true;
  }
  $("#sweep-param").value = ex.sweep.parameter;
  $("#sweep-from").value = ex.sweep.from;
  $("#sweep-to").value = ex.sweep.to;
  $("#sweep-num").value = ex.sweep.num;
  await analyse();
}

async function start() {
  const key = sessionStorage.getItem("syncpin-api-key");
  if (key) $("#api-key").value = key;
  $("#api-key").addEventListener("change", () => sessionStorage.setItem("syncpin-api-key", $("#api-key").value));
  try {
    const list = await api("/app/examples");
    list.examples.forEach((e) => {
      const o = document.createElement("option");
      o.value = e.name;
      o.textContent = e.title;
      $("#example").appendChild(o);
    });
  } catch (e) { setStatus("#status", String(e.message || e), true); }
  $("#example").addEventListener("change", (e) => { if (e.target.value) loadExample(e.target.value).catch((x) => setStatus("#status", String(x.message || x), true)); });
  $("#file").addEventListener("change", async (e) => {
    const f = e.target.files[0];
    if (!f) return;
    try {
      const net = parseNetwork(await f.text(), f.name);
      $("#edges").value = edgesText(net);
      await analyse();
    } catch (x) { setStatus("#status", `${f.name}: ${x.message || x}`, true); }
  });
  $("#analyse").addEventListener("click", analyse);
  $("#catalogue-btn").addEventListener("click", catalogue);
  $("#msf-btn").addEventListener("click", computeMSF);
  $("#msf-use").addEventListener("click", () => { if (state.msf && state.msf.sigma_c) { $("#sigma-c").value = fmt(state.msf.sigma_c); analyse(); } });
  $("#run").addEventListener("click", runSweep);
  $("#cancel").addEventListener("click", cancelSweep);
  $("#dl-json").addEventListener("click", saveJSON);
  $("#dl-csv").addEventListener("click", saveCSV);
  $("#dl-svg").addEventListener("click", () => save(new Blob([svgText($("#sweep"))], { type: "image/svg+xml" }), "syncpin-sweep.svg"));
  $("#dl-png").addEventListener("click", () => savePNG($("#sweep"), "syncpin-sweep.png"));
  $("#dl-msf-svg").addEventListener("click", () => save(new Blob([svgText($("#msf"))], { type: "image/svg+xml" }), "syncpin-msf.svg"));
  $("#dl-graph-svg").addEventListener("click", () => save(new Blob([svgText($("#graph"))], { type: "image/svg+xml" }), "syncpin-network.svg"));
  drawSweep();
  const example = new URLSearchParams(location.search).get("example");
  if (example) await loadExample(example).catch((x) => setStatus("#status", String(x.message || x), true));
}

start();
