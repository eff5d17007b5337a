// syncpin web app: plain JavaScript and SVG, no framework, no build step. It calls the public /v1 API of the
// service that serves it (same origin) and draws everything itself. Sections: network input and parsing
// (edge list, Matrix Market, GraphML), analysis (POST /v1/analyses), pattern choice (orbits, given clusters,
// the catalogue of POST /v1/patterns), MSF (POST /v1/msf), a verification sweep (POST /v1/simulations, then
// its text/event-stream read with fetch so that an API key can be sent), and downloads.
"use strict";

// Colours: the TOP_K largest non-trivial clusters get one colour each (never recycled), every other
// non-trivial cluster one grey, single nodes a lighter grey. The first nine are syncpin.plot.CLUSTER_COLOURS
// (without its grey), then their light tab20 partners and two dark ones: 20 colours told apart side by side.
const PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22",
  "#aec7e8", "#ff9896", "#98df8a", "#ffbb78", "#c5b0d5", "#c49c94", "#f7b6d2", "#9edae5", "#dbdb8d", "#393b79", "#637939"];
const TOP_K = PALETTE.length;
const REST_GREY = "#8c8c8c", SINGLE_GREY = "#d4d4d4";
const X_TO_Y = [[0, 0, 0], [1, 0, 0], [0, 0, 0]];  // Lorenz, x drives y (paper Sec. IV)
const MAX_DRAWN_NODES = 300;  // above this the network is drawn as its cluster graph (the quotient)
const QUOTIENT_TOP = 40;      // the quotient shows the largest clusters and their neighbours...
const QUOTIENT_MAX = 150;     // ...up to this many cluster nodes (a readable force layout)
const MAX_GEO_NODES = 20000;  // with coordinates, every node is drawn up to this many
const LISTED = 100;           // non-trivial clusters listed by name (the rest counted)
const MAX_LABELS = 5;         // threshold labels in a chart ("a handful"); the others are listed below it
const CLUSTER_LINES = 4;      // per-cluster eta (eq. 29) lines: the largest clusters only
const LEGEND_CLUSTERS = 6;    // clusters with their own legend entry in the sweep chart
const FLOOR = 1e-12;          // errors below this are drawn at it, marked as clipped (a log axis cannot show 0)
const SVG_NS = "http://www.w3.org/2000/svg";

const $ = (sel) => document.querySelector(sel);
const state = { network: null, analysis: null, job: null, points: [], result: null, msf: null, abort: null,
  rank: new Map(), sendLabels: false, ready: Promise.resolve() };

// The colour of cluster k of the current analysis (state.rank: its place among the non-trivial clusters by
// size, largest first; single nodes have no rank).
function colour(k) {
  const r = state.rank.get(k);
  if (r === undefined) return SINGLE_GREY;
  return r < TOP_K ? PALETTE[r] : REST_GREY;
}

// A node id with its label beside it, when the network has labels ("12 (bus 7)").
function nodeName(i) {
  const labels = state.network && state.network.labels;
  const l = labels ? labels[i] : null;
  return l !== null && l !== undefined && l !== "" && l !== String(i) ? `${i} (${l})` : String(i);
}

// |Aut| from its exact decimal string: exact up to 15 digits, else m.mmm × 10^k (no float overflow: the
// exponent is the digit count, the mantissa the leading digits).
function groupOrder(s) {
  s = String(s);
  if (s.length <= 15) return s;
  return `${s[0]}.${s.slice(1, 4)} × 10^${s.length - 1}`;
}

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
// Optional comment lines '# label <id> <text>' name a node and '# xy <id> <x> <y>' place it (e.g. a bus's
// geographic coordinates: the network is then drawn where its nodes are). When some id is not an integer
// the ids are names: nodes are numbered 0.. in order of appearance and the names are their labels.
function parseEdgeList(text) {
  const rows = [], labelLines = [], xyLines = [];
  let declared = null;
  text.split(/\r?\n/).forEach((line, k) => {
    const m = line.match(/^\s*[#%].*\bn=(\d+)/);
    if (m) declared = parseInt(m[1], 10);
    const lab = line.match(/^\s*#\s*label\s+(\S+)\s+(.*?)\s*$/);
    if (lab) { labelLines.push([lab[1], lab[2], k]); return; }
    const xy = line.match(/^\s*#\s*xy\s+(\S+)\s+(\S+)\s+(\S+)\s*$/);
    if (xy) { xyLines.push([xy[1], Number(xy[2]), Number(xy[3]), k]); return; }
    const body = line.replace(/[#%].*$/, "").trim();
    if (!body) return;
    const parts = body.split(/[\s,;]+/);
    if (parts.length < 2) throw new Error(`line ${k + 1}: expected 'i j [weight]', got '${body}'`);
    const w = parts.length > 2 ? Number(parts[2]) : 1;
    if (!(w > 0)) throw new Error(`line ${k + 1}: the weight must be > 0: '${body}'`);
    rows.push([parts[0], parts[1], w, k]);
  });
  if (!rows.length) throw new Error("no edges found");
  const integral = (t) => /^\d+$/.test(t);
  const named = rows.some((r) => !integral(r[0]) || !integral(r[1]));
  const names = new Map();
  const id = (t, k) => {
    if (!named) return Number(t);
    if (!names.has(t)) names.set(t, names.size);
    return names.get(t);
  };
  const edges = rows.map(([i, j, w, k]) => [id(i, k), id(j, k), w]);
  const n = Math.max(edges.reduce((m, e) => Math.max(m, e[0] + 1, e[1] + 1), 0), named ? 0 : declared || 0);
  const net = { num_nodes: n, edges };
  const lookup = (t, k) => {
    const i = named ? names.get(t) : (integral(t) ? Number(t) : undefined);
    if (i === undefined || i >= n) throw new Error(`line ${k + 1}: no node '${t}'`);
    return i;
  };
  if (named || labelLines.length) {
    net.labels = named ? [...names.keys()] : Array.from({ length: n }, (_, i) => String(i));
    labelLines.forEach(([t, l, k]) => { net.labels[lookup(t, k)] = l; });
  }
  if (xyLines.length) {
    net.coordinates = new Array(n).fill(null);
    xyLines.forEach(([t, x, y, k]) => {
      if (!Number.isFinite(x) || !Number.isFinite(y)) throw new Error(`line ${k + 1}: '# xy ${t}' needs two numbers`);
      net.coordinates[lookup(t, k)] = [x, y];
    });
  }
  return net;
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

// GraphML: nodes in document order get ids 0.., their GraphML ids are their labels, edges read their
// 'weight' data key when declared, nodes their 'x' and 'y' keys (coordinates) when declared.
function parseGraphML(text) {
  const doc = new DOMParser().parseFromString(text, "application/xml");
  if (doc.getElementsByTagName("parsererror").length) throw new Error("GraphML: not well-formed XML");
  let weightKey = null;
  const nodeKeys = {};
  for (const key of doc.getElementsByTagName("key")) {
    const name = (key.getAttribute("attr.name") || "").toLowerCase(), where = key.getAttribute("for");
    if (name === "weight" && where !== "node") weightKey = key.getAttribute("id");
    if ((name === "x" || name === "y") && where === "node") nodeKeys[key.getAttribute("id")] = name;
  }
  const ids = new Map(), xy = [];
  for (const node of doc.getElementsByTagName("node")) {
    ids.set(node.getAttribute("id"), ids.size);
    const p = {};
    for (const d of node.getElementsByTagName("data")) if (nodeKeys[d.getAttribute("key")]) p[nodeKeys[d.getAttribute("key")]] = Number(d.textContent);
    xy.push(Number.isFinite(p.x) && Number.isFinite(p.y) ? [p.x, p.y] : null);
  }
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
  const net = { num_nodes: ids.size, edges: [...seen.values()], labels: [...ids.keys()] };
  if (xy.some((p) => p)) net.coordinates = xy;
  return net;
}

function parseNetwork(text, filename = "") {
  const name = filename.toLowerCase();
  if (name.endsWith(".mtx") || text.startsWith("%%MatrixMarket")) return parseMatrixMarket(text);
  if (name.endsWith(".graphml") || name.endsWith(".xml") || /^\s*<\?xml|<graphml/.test(text)) return parseGraphML(text);
  return parseEdgeList(text);
}

// The page's edge-list text of a network, its labels and coordinates as '# label' and '# xy' lines.
function edgesText(net) {
  const out = [`# n=${net.num_nodes}`];
  (net.labels || []).forEach((l, i) => { if (l !== null && l !== undefined && String(l) !== String(i)) out.push(`# label ${i} ${l}`); });
  (net.coordinates || []).forEach((p, i) => { if (p) out.push(`# xy ${i} ${p[0]} ${p[1]}`); });
  return out.concat(net.edges.map((e) => (e[2] === 1 ? `${e[0]} ${e[1]}` : `${e[0]} ${e[1]} ${e[2]}`))).join("\n") ;
}

// The network as the API takes it: labels only when the API knows network.labels (its OpenAPI schema
// says so), coordinates never (they are the page's, for drawing).
function wireNetwork(net) {
  const out = { num_nodes: net.num_nodes, edges: net.edges };
  if (state.sendLabels && net.labels) out.labels = net.labels.map(String);
  return out;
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

// Threshold labels without overlaps: each label (in priority order) goes right of its line, or left when
// it would leave the plot, in the first of `rows` rows where it overlaps no label already placed; a label
// with no room is not drawn and is returned, for the caller to list beside the chart. At most `max` labels.
function placeLabels(svg, labels, box, rows, max) {
  const taken = Array.from({ length: rows }, () => []);
  const left = [];
  let placed = 0;
  labels.forEach((v) => {
    if (placed >= max) { left.push(v); return; }
    const t = text(svg, 0, 0, v.label, { fill: v.colour, "font-size": 10, class: "threshold-label" });
    const w = t.getComputedTextLength ? t.getComputedTextLength() : 6 * v.label.length;
    let x = v.px + 3;
    if (v.edge === "right" || x + w > box.x1) x = v.px - 3 - w;
    x = Math.max(box.x0 + 1, Math.min(x, box.x1 - w - 1));
    const row = taken.findIndex((list) => list.every(([a, b]) => x + w + 3 < a || x > b + 3));
    if (row < 0) { t.remove(); left.push(v); return; }
    taken[row].push([x, x + w]);
    t.setAttribute("x", x.toFixed(1));
    t.setAttribute("y", (box.y0 + 11 + 12 * row).toFixed(1));
    placed++;
  });
  return left;
}

// A line chart: series [{label, colour, dash, points: [[x, y]], legend}], vertical lines [{x, label, colour}],
// shaded x bands [[lo, hi]], a log or linear y axis. Values below the log axis's floor are drawn at it as
// open down-triangles (clipped) and the legend says so; vertical lines outside the x range are drawn as an
// arrow at the edge that carries their value (clipped). Returns the vertical lines left without a label.
function lineChart(svg, opts) {
  clear(svg);
  const W = +svg.getAttribute("width"), H = +svg.getAttribute("height");
  const m = { l: 62, r: 150, t: 22, b: 40 };
  const all = opts.series.flatMap((s) => s.points).filter((p) => Number.isFinite(p[1]));
  let [x0, x1] = opts.xdomain || [Math.min(...all.map((p) => p[0])), Math.max(...all.map((p) => p[0]))];
  if (!Number.isFinite(x0) || !Number.isFinite(x1)) { x0 = 0; x1 = 1; }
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
  // vertical lines: one line per distinct x, their labels merged ("η_induce, η 0 19.67"), the ones outside
  // the range as an arrow at the edge
  const byX = [];
  (opts.vlines || []).forEach((v) => {
    const same = byX.find((u) => Math.abs(u.x - v.x) <= 1e-9 * Math.max(1, Math.abs(v.x)));
    if (same) same.names.push(v.name || v.label); else byX.push({ ...v, names: [v.name || v.label] });
  });
  const labels = [];
  byX.forEach((v) => {
    const name = v.names.join(", ");
    if (v.x < x0 || v.x > x1) {
      const right = v.x > x1, px = right ? W - m.r : m.l;
      el("path", { d: right ? `M${px - 7},${m.t + 3}l6,4l-6,4z` : `M${px + 7},${m.t + 3}l-6,4l6,4z`, fill: v.colour, class: "clipped" }, svg);
      labels.push({ ...v, px, edge: right ? "right" : "left", label: `${right ? "" : "← "}${name} ${fmt(v.x)}${right ? " →" : ""} (beyond the range)` });
      return;
    }
    el("line", { x1: X(v.x), x2: X(v.x), y1: m.t, y2: H - m.b, stroke: v.colour, "stroke-dasharray": "6 3", "stroke-width": 1.3 }, svg);
    labels.push({ ...v, px: X(v.x), label: v.name ? `${name} ${fmt(v.x)}` : name });
  });
  const unlabelled = placeLabels(svg, labels, { x0: m.l, x1: W - m.r, y0: m.t }, 4, opts.maxLabels || MAX_LABELS);
  const legend = el("g", {}, svg);
  const legendRows = Math.floor((H - m.t - m.b - 6) / 14) - 1;
  let row = 0, clipped = 0;
  const legendLine = (label, colour, dash, marker) => {
    const ly = m.t + 6 + 14 * row++;
    if (marker) el("path", { d: `M${W - m.r + 17},${ly - 3}l8,0l-4,7z`, fill: "none", stroke: colour }, legend);
    else el("line", { x1: W - m.r + 10, x2: W - m.r + 34, y1: ly, y2: ly, stroke: colour, "stroke-width": 2, "stroke-dasharray": dash || "none" }, legend);
    text(legend, W - m.r + 38, ly + 4, label.length > 17 ? label.slice(0, 16) + "…" : label);
  };
  const unlisted = [];
  opts.series.forEach((s) => {
    const pts = s.points.filter((p) => Number.isFinite(p[1])).sort((a, b) => a[0] - b[0]);
    if (!pts.length) return;
    const d = pts.map((p, i) => `${i ? "L" : "M"}${X(p[0]).toFixed(1)},${Y(p[1]).toFixed(1)}`).join("");
    el("path", { d, fill: "none", stroke: s.colour, "stroke-width": s.legend === false ? 0.8 : 1.6, "stroke-dasharray": s.dash || "none" }, svg);
    pts.forEach((p) => {
      if (opts.logy && p[1] < FLOOR) {  // clipped at the floor: an open down-triangle
        clipped++;
        el("path", { d: `M${(X(p[0]) - 4).toFixed(1)},${(Y(p[1]) - 4).toFixed(1)}l8,0l-4,7z`, fill: "#fff", stroke: s.colour, class: "clipped" }, svg);
      } else if (s.markers) el("circle", { cx: X(p[0]), cy: Y(p[1]), r: 2.5, fill: s.colour }, svg);
    });
    if (s.legend === false) { unlisted.push(s); return; }
    if (row < legendRows - 1) legendLine(s.label, s.colour, s.dash); else unlisted.push(s);
  });
  if (unlisted.length) legendLine(opts.othersLabel || `${unlisted.length} more curves`, REST_GREY);
  if (clipped) legendLine(`clipped: < ${FLOOR.toExponential(0)}`, "#333", null, true);
  return unlabelled;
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
    await state.ready;
    const net = readNetwork();
    const body = { network: wireNetwork(net), pattern: patternChoice() };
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

// The clusters' ranks: non-trivial clusters by size (largest first, then by index); single nodes none.
function rankClusters(a) {
  const order = a.clusters.map((c, k) => k).filter((k) => a.clusters[k].length > 1)
    .sort((x, y) => a.clusters[y].length - a.clusters[x].length || x - y);
  state.rank = new Map(order.map((k, r) => [k, r]));
  return order;
}

// Counts of the analysis's clusters: the page's own, and the analysis's symmetry.summary by kind when the
// API sends one (twins, leaves / hanging trees, ...), each shown with a data-count / data-kind attribute.
function clusterCounts(a) {
  const nontrivial = a.clusters.filter((c) => c.length > 1).length;
  return { clusters: a.clusters.length, nontrivial, singletons: a.clusters.length - nontrivial };
}

// symmetry.summary (the API's counts by kind, engine.kinds), as [key, count, words] in reading order; the
// keys are the summary's own field paths.
function summaryKinds(a) {
  const s = a.symmetry && a.symmetry.summary;
  if (!s || typeof s !== "object") return [];
  const out = [];
  const add = (key, words) => {
    const v = key.split(".").reduce((o, k) => (o && typeof o === "object" ? o[k] : undefined), s);
    if (typeof v === "number") out.push([key, v, words]);
  };
  add("clusters.twins", "non-trivial clusters by kind: twins");
  add("clusters.hanging_twins", " (hanging from one hub:");
  add("clusters.leaves", "), leaves / hanging trees");
  add("clusters.other", ", other");
  add("num_factors", "; factors of Aut");
  add("factors.twins", ": twins");
  add("factors.leaves", ", leaves");
  add("factors.hanging_twins", " (hanging:");
  add("factors.other", "), other");
  add("num_hanging_nodes", "; nodes in hanging trees");
  return out;
}

function showAnalysis(a) {
  const order = rankClusters(a);
  const counts = clusterCounts(a);
  const rows = [
    ["nodes / edges", `${a.num_nodes} / ${a.num_edges}`],
    ["|Aut|", groupOrder(a.symmetry.group_order), "aut"],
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
    const span = document.createElement("span");
    span.textContent = v;
    if (id) span.id = id;
    td.appendChild(span);
    if (id === "aut" && v !== String(a.symmetry.group_order)) {  // the exact value, on demand
      const digits = String(a.symmetry.group_order).length;
      const btn = document.createElement("button");
      btn.id = "aut-exact-btn";
      btn.className = "linkish";
      btn.textContent = `exact (${digits} digits)`;
      const exact = document.createElement("span");
      exact.id = "aut-exact";
      exact.hidden = true;
      exact.textContent = String(a.symmetry.group_order);
      btn.addEventListener("click", () => { exact.hidden = !exact.hidden; });
      td.appendChild(btn);
      td.appendChild(exact);
    }
  });
  const reasons = Object.entries(a.reasons || {});
  const singleReasons = reasons.filter(([, v]) => /single node/.test(v)).length;
  $("#reasons").textContent = reasons.filter(([, v]) => !/single node/.test(v)).slice(0, 20).map(([k, v]) => `${k}: ${v}`).join(" · ")
    + (singleReasons ? `${reasons.length > singleReasons ? " · " : ""}${singleReasons} single-node clusters have no transverse block (no η)` : "");
  // the counts, then the non-trivial clusters (largest first), then the single nodes in one line
  const sum = $("#cluster-summary");
  sum.innerHTML = "";
  const count = (key, n, what) => {
    const b = document.createElement("b");
    b.dataset.count = key;
    b.textContent = String(n);
    sum.appendChild(b);
    sum.appendChild(document.createTextNode(` ${what}`));
  };
  count("clusters", counts.clusters, "clusters: ");
  count("nontrivial", counts.nontrivial, "non-trivial, ");
  count("singletons", counts.singletons, "single-node");
  const kinds = summaryKinds(a);
  if (kinds.length) {
    sum.appendChild(document.createElement("br"));
    kinds.forEach(([k, n, words]) => {
      const b = document.createElement("b");
      b.dataset.kind = k;
      b.textContent = String(n);
      sum.appendChild(document.createTextNode(`${words} `));
      sum.appendChild(b);
    });
  }
  if (order.length > TOP_K) sum.appendChild(document.createTextNode(` · the ${TOP_K} largest coloured, the rest grey`));
  const eta = new Map((a.cluster_thresholds || []).map((c) => [c.cluster, c.eta]));
  const box = $("#clusters");
  box.innerHTML = "";
  const line = (k) => {
    const c = a.clusters[k];
    const div = document.createElement("div");
    div.className = "cluster";
    div.dataset.cluster = String(k);
    const chip = document.createElement("span");
    chip.className = "chip";
    chip.style.background = colour(k);
    div.appendChild(chip);
    const names = c.slice(0, 12).map(nodeName).join(", ") + (c.length > 12 ? `, … (${c.length})` : "");
    div.appendChild(document.createTextNode(`${k}: {${names}}` + (eta.has(k) && eta.get(k) !== null ? `  η (eq. 29) ${fmt(eta.get(k))}` : "")));
    box.appendChild(div);
  };
  order.slice(0, LISTED).forEach(line);
  if (order.length > LISTED) {
    const more = document.createElement("div");
    more.className = "cluster";
    more.textContent = `… ${order.length - LISTED} more non-trivial clusters (each of ${a.clusters[order[LISTED]].length} nodes or fewer)`;
    box.appendChild(more);
  }
  if (counts.singletons) {
    const singles = a.clusters.filter((c) => c.length === 1).map((c) => c[0]);
    const div = document.createElement("div");
    div.className = "cluster singletons";
    const chip = document.createElement("span");
    chip.className = "chip";
    chip.style.background = SINGLE_GREY;
    div.appendChild(chip);
    div.appendChild(document.createTextNode(`${counts.singletons} single-node cluster${counts.singletons > 1 ? "s" : ""}: `
      + singles.slice(0, 8).map(nodeName).join(", ") + (singles.length > 8 ? ", …" : "")));
    box.appendChild(div);
  }
  drawGraph(a);
  drawHeatmap(a);
  drawSpectra(a);
  drawSweep();
}

// A force layout (spring embedder with repulsion and a weak pull to the centre, deterministic start on a
// circle), free of the frame while it runs, then fitted into it with a margin of the largest radius: no node
// is pushed against the border. A last pass moves overlapping nodes apart.
function forceLayout(n, links, W, H, radius, steps = 300) {
  const pos = Array.from({ length: n }, (_, i) => [Math.cos(2 * Math.PI * i / Math.max(n, 1)), Math.sin(2 * Math.PI * i / Math.max(n, 1))]);
  const k = 1 / Math.sqrt(Math.max(n, 1));
  for (let s = 0; s < steps; s++) {
    const disp = pos.map(() => [0, 0]);
    for (let i = 0; i < n; i++) for (let j = i + 1; j < n; j++) {
      const dx = pos[i][0] - pos[j][0], dy = pos[i][1] - pos[j][1], d2 = dx * dx + dy * dy + 1e-6;
      const f = k * k / d2;
      disp[i][0] += dx * f; disp[i][1] += dy * f; disp[j][0] -= dx * f; disp[j][1] -= dy * f;
    }
    links.forEach(([i, j]) => {
      const dx = pos[i][0] - pos[j][0], dy = pos[i][1] - pos[j][1], d = Math.sqrt(dx * dx + dy * dy) + 1e-6;
      const f = d / k;
      disp[i][0] -= dx * f; disp[i][1] -= dy * f; disp[j][0] += dx * f; disp[j][1] += dy * f;
    });
    const t = 0.1 * (1 - s / steps) + 0.002;
    pos.forEach((p, i) => {
      disp[i][0] -= 0.05 * p[0] / k; disp[i][1] -= 0.05 * p[1] / k;  // gravity: keeps components together
      const [dx, dy] = disp[i], d = Math.sqrt(dx * dx + dy * dy) + 1e-9;
      p[0] += dx / d * Math.min(d, t); p[1] += dy / d * Math.min(d, t);
    });
  }
  return fitAndSeparate(pos, W, H, radius);
}

// Positions scaled into [margin, W - margin] x [margin, H - margin] (one scale for both axes, centred),
// then overlapping circles pushed apart within the frame.
function fitAndSeparate(pos, W, H, radius, flipY = false) {
  const n = pos.length;
  if (!n) return pos;
  const rmax = Math.max(...pos.map((_, i) => radius(i)));
  const margin = rmax + 6;
  const xs = pos.map((p) => p[0]), ys = pos.map((p) => p[1]);
  const [ax, bx, ay, by] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const sx = bx > ax ? (W - 2 * margin) / (bx - ax) : Infinity, sy = by > ay ? (H - 2 * margin) / (by - ay) : Infinity;
  const sc = Math.min(sx, sy);
  const cx = (ax + bx) / 2, cy = (ay + by) / 2;
  const out = pos.map(([x, y]) => [W / 2 + (Number.isFinite(sc) ? (x - cx) * sc : 0),
    H / 2 + (Number.isFinite(sc) ? (flipY ? cy - y : y - cy) * sc : 0)]);
  if (n > 400) return out;  // geographic drawings of big grids: small dots, drawn where they are
  for (let it = 0; it < 60; it++) {
    let moved = false;
    for (let i = 0; i < n; i++) for (let j = i + 1; j < n; j++) {
      const need = radius(i) + radius(j) + 1.5;
      let dx = out[j][0] - out[i][0], dy = out[j][1] - out[i][1];
      const d = Math.sqrt(dx * dx + dy * dy);
      if (d >= need) continue;
      if (d < 1e-6) { dx = Math.cos(i + j); dy = Math.sin(i + j); } else { dx /= d; dy /= d; }
      const push = (need - d) / 2 + 0.01;
      out[i][0] -= dx * push; out[i][1] -= dy * push; out[j][0] += dx * push; out[j][1] += dy * push;
      moved = true;
    }
    out.forEach((p, i) => {
      const r = radius(i) + 2;
      p[0] = Math.min(W - r, Math.max(r, p[0]));
      p[1] = Math.min(H - r, Math.max(r, p[1]));
    });
    if (!moved) break;
  }
  return out;
}

// The clusters the quotient drawing shows: the QUOTIENT_TOP largest non-trivial ones, then their neighbours
// in the control network (grey or light grey), up to QUOTIENT_MAX.
function quotientSelection(a, order) {
  const chosen = order.slice(0, QUOTIENT_TOP);
  const inside = new Set(chosen);
  const nbrs = new Map();
  (a.control_links || []).forEach(([l, m]) => {
    if (!nbrs.has(l)) nbrs.set(l, []);
    nbrs.get(l).push(m);
  });
  for (const l of chosen.slice()) {
    for (const m of nbrs.get(l) || []) {
      if (inside.size >= QUOTIENT_MAX) break;
      if (!inside.has(m)) { inside.add(m); chosen.push(m); }
    }
  }
  for (let k = 0; inside.size < Math.min(QUOTIENT_MAX, a.clusters.length) && k < a.clusters.length; k++)
    if (!inside.has(k)) { inside.add(k); chosen.push(k); }
  return chosen;
}

function drawGraph(a) {
  const svg = $("#graph");
  clear(svg);
  const W = +svg.getAttribute("width"), H = +svg.getAttribute("height");
  const member = new Array(a.num_nodes).fill(0);
  a.clusters.forEach((c, k) => c.forEach((i) => { member[i] = k; }));
  const coords = state.network && state.network.coordinates;
  const geo = coords && coords.length === a.num_nodes && coords.every((p) => p) && a.num_nodes <= MAX_GEO_NODES;
  const quotient = !geo && a.num_nodes > MAX_DRAWN_NODES;
  const order = [...state.rank.keys()];
  let n, links, colourOf, radius, labelOf, pos, ids = null;
  if (quotient) {
    ids = quotientSelection(a, order);
    const at = new Map(ids.map((k, i) => [k, i]));
    n = ids.length;
    links = (a.control_links || []).filter(([l, m]) => l < m && at.has(l) && at.has(m)).map(([l, m]) => [at.get(l), at.get(m)]);
    colourOf = (i) => colour(ids[i]);
    radius = (i) => Math.min(3 + 2 * Math.sqrt(a.clusters[ids[i]].length), 14);
    labelOf = (i) => `cluster ${ids[i]}: ${a.clusters[ids[i]].length} nodes {${a.clusters[ids[i]].slice(0, 6).map(nodeName).join(", ")}${a.clusters[ids[i]].length > 6 ? ", …" : ""}}`;
    pos = forceLayout(n, links, W, H, radius, n > 150 ? 150 : 300);
    $("#graph-title").textContent = `Cluster graph (quotient: ${a.clusters.length} clusters of ${a.num_nodes} nodes)`
      + (n < a.clusters.length ? `: the ${Math.min(QUOTIENT_TOP, order.length)} largest and their neighbours, ${n} drawn` : "");
  } else {
    n = a.num_nodes;
    links = state.network.edges.map((e) => [e[0], e[1]]);
    colourOf = (i) => colour(member[i]);
    // the non-trivial clusters' nodes a little larger than single nodes, so that they stand out
    radius = geo ? ((i) => (state.rank.has(member[i]) ? 3 : 1.6)) : ((i) => (n > 60 ? 4 : 8));
    labelOf = (i) => `node ${nodeName(i)}, cluster ${member[i]}`;
    pos = geo ? fitAndSeparate(coords.map((p) => p.slice()), W, H, radius, true) : forceLayout(n, links, W, H, radius, n > 150 ? 150 : 300);
    $("#graph-title").textContent = geo ? `Network at its coordinates (${n} nodes, coloured by cluster)` : "Network (coloured by cluster)";
  }
  const edgeG = el("g", { stroke: "#bbb", "stroke-width": geo ? 0.4 : 1 }, svg);
  links.slice(0, 40000).forEach(([i, j]) => el("line", { x1: pos[i][0].toFixed(1), y1: pos[i][1].toFixed(1), x2: pos[j][0].toFixed(1), y2: pos[j][1].toFixed(1) }, edgeG));
  // grey first, coloured on top
  const drawOrder = pos.map((_, i) => i).sort((x, y) => rankOf(x) - rankOf(y) || x - y);
  function rankOf(i) {
    const k = quotient ? ids[i] : member[i];
    const r = state.rank.get(k);
    return r === undefined ? -2 : r >= TOP_K ? -1 : TOP_K - r;
  }
  drawOrder.forEach((i) => {
    const p = pos[i];
    const c = el("circle", { cx: p[0].toFixed(1), cy: p[1].toFixed(1), r: radius(i), fill: colourOf(i), stroke: geo ? "none" : "#333", "stroke-width": 0.5 }, svg);
    el("title", {}, c).textContent = labelOf(i);
    if (!quotient && !geo && n <= 40) text(svg, p[0], p[1] + 3.5, String(i), { "text-anchor": "middle", fill: colourOf(i) === SINGLE_GREY ? "#333" : "#fff", "font-size": 9 });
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
  // index labels every `every` cells, so that two never overlap (about 14 px per label)
  const every = Math.ceil(14 / cell);
  if (M <= 30) for (let k = 0; k < M; k += every) {
    text(svg, x0 - 4, y0 + (k + 0.5) * cell + 4, String(k), { "text-anchor": "end", fill: colour(k) === SINGLE_GREY ? "#777" : colour(k) });
    text(svg, x0 + (k + 0.5) * cell, y0 + side + 12, String(k), { "text-anchor": "middle", fill: colour(k) === SINGLE_GREY ? "#777" : colour(k) });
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
  // what is left out is said, not dropped silently: the blocks beyond the last 11, values beyond 2000 a row
  const cut = rows.length - shown.length, long = shown.filter((r) => r.values.length > 2000).length;
  if (cut || long) text(svg, 4, 10, [cut ? `${cut} of ${rows.length - 1} B blocks not shown` : "",
    long ? `${long} row(s) cut at 2000 values` : ""].filter(Boolean).join("; "), { "font-size": 10, fill: "#777", class: "clipped-note" });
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
    const right = X(-a.lambda_min) + 50 > W;  // near the right edge: the label goes left of its line
    text(svg, X(-a.lambda_min) + (right ? -3 : 3), H - m.b - 4, `−λ_min`, { fill: "#d62728", "text-anchor": right ? "end" : "start" });
  }
  niceTicks(x0, x1).forEach((t) => text(svg, X(t), H - m.b + 15, fmt(t), { "text-anchor": "middle" }));
  text(svg, (m.l + W) / 2, H - 5, "eigenvalue", { "text-anchor": "middle" });
}

// ------------------------------------------------------------------------------------------------ patterns

async function catalogue() {
  const box = $("#catalogue");
  box.textContent = "loading the catalogue…";
  try {
    await state.ready;
    const body = { network: wireNetwork(readNetwork()), limit: 8 };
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
    // the API's defaults (num_points, t_transient, t_measure) unless typed: the σ_c shown is then the one
    // POST /v1/msf gives by default
    const body = { model: { name: "lorenz" }, coupling: X_TO_Y,
      sigma_range: [parseFloat($("#msf-from").value), parseFloat($("#msf-to").value)] };
    const num = parseInt($("#msf-num").value, 10);
    if (num > 0) body.num_points = num;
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
    vlines: r.sigma_c === null ? [] : [{ x: r.sigma_c, name: "σ_c", colour: "#d62728" }],
    xlabel: "σ", ylabel: "Λ (largest transverse Lyapunov exponent)", title: "master stability function, stable intervals shaded",
  });
}

// ---------------------------------------------------------------------------------------------------- sweep

// Seeds as typed: "3", "0,1,2" or "0-4"; empty: seed 0 (the API's default).
function parseSeeds(t) {
  t = (t || "").trim();
  if (!t) return [0];
  const m = t.match(/^(\d+)\s*-\s*(\d+)$/);
  if (m) return Array.from({ length: Math.max(0, +m[2] - +m[1] + 1) }, (_, k) => +m[1] + k);
  return t.split(/[\s,]+/).filter(Boolean).map(Number);
}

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
    await state.ready;
    const net = readNetwork();
    const param = $("#sweep-param").value;
    const values = linspace(parseFloat($("#sweep-from").value), parseFloat($("#sweep-to").value),
      parseInt($("#sweep-num").value, 10));
    const seeds = parseSeeds($("#seeds").value);
    const body = { network: wireNetwork(net), pattern: patternChoice(), model: { name: "lorenz" }, coupling: X_TO_Y,
      epsilon: epsilon() || 1, sweep: { parameter: param, values },
      t_transient: parseFloat($("#t-transient").value), t_measure: parseFloat($("#t-measure").value) };
    if (seeds.length > 1) body.seeds = seeds; else body.seed = seeds[0];
    if (param === "eta") body.control = { eta: 0 };
    if (stability()) body.stability = stability();
    const job = await api("/v1/simulations", body);
    state.job = { id: job.id, parameter: param, total: values.length * seeds.length, events: job.links.events, values, seeds,
      t_transient: body.t_transient, t_measure: body.t_measure };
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

// The swept range of the current (or next) sweep, for "not reached in [a, b]".
function sweptRange() {
  const vals = state.job && state.job.values;
  if (vals && vals.length) return [Math.min(...vals), Math.max(...vals)];
  return [parseFloat($("#sweep-from").value), parseFloat($("#sweep-to").value)];
}

// A measured threshold as the page reports it: "not reached in [a, b]" when no value of the range locked
// (null), "b (the range end: ...)" when only the last value did (the sweep cannot tell that it stays
// locked beyond), else the value.
function measuredText(v, reason) {
  const [lo, hi] = sweptRange();
  if (v === null || v === undefined) return `not reached in [${fmt(lo)}, ${fmt(hi)}]` + (reason ? ` (${reason})` : "");
  if (Array.isArray(v)) return `(${v.map((x) => (x === null ? "not reached" : fmt(x))).join(", ")})`;
  if (v >= hi) return `${fmt(v)} (the range end: only the last value locked; widen the range to confirm)`;
  return fmt(v);
}

function showMeasured(r) {
  const m = r.measured || {}, p = r.predicted || {};
  const names = r.parameter === "epsilon" ? [["ε window", "epsilon_window"]] : [["η_induce", "eta_induce"], ["η_control", "eta_control"]];
  const seeds = (m.seeds && m.seeds.length ? m.seeds : state.job.seeds) || [];
  const tol = m.relative_tolerance ? `${fmt(m.relative_tolerance)} × the attractor's scale = ${fmt(m.tolerance)}` : fmt(m.tolerance);
  const box = $("#measured");
  box.innerHTML = "";
  names.forEach(([label, k], i) => {
    const span = document.createElement("span");
    span.dataset.measured = k;
    const spread = m.spread && m.spread[k] && seeds.length > 1 ? ` [${m.spread[k].map((x) => (x === null ? "not reached" : fmt(x))).join("–")}]` : "";
    span.textContent = `${i ? " · " : ""}${label}: measured ${measuredText(m[k], (m.reasons || {})[k])}${spread}, predicted `
      + (Array.isArray(p[k]) ? `(${p[k].map(fmt).join(", ")})` : fmt(p[k]));
    box.appendChild(span);
  });
  box.appendChild(document.createTextNode(` (${seeds.length > 1 ? "median over seeds" : "seed"} ${seeds.join(", ")}; `
    + `lock tolerance ${tol}; transient ${fmt(state.job.t_transient)}, window ${fmt(state.job.t_measure)})`));
}

function predictedLines(parameter) {
  const lines = [];
  const src = (state.result && state.result.predicted) || null;
  const a = state.analysis;
  if (parameter === "eta") {
    const induce = src ? src.eta_induce : a && a.eta_induce, control = src ? src.eta_control : a && a.eta_control;
    if (induce !== null && induce !== undefined) lines.push({ x: induce, name: "η_induce", colour: "#000" });
    if (control !== null && control !== undefined) lines.push({ x: control, name: "η_control", colour: "#555" });
    const per = src && src.cluster_eta ? src.cluster_eta.map((eta, cluster) => ({ cluster, eta }))
      : (a ? a.cluster_thresholds : []);
    // eq. (29) per cluster: the CLUSTER_LINES largest clusters only (the cluster list has every value)
    per.filter((c) => c.eta !== null && c.eta !== undefined && state.rank.has(c.cluster) && state.rank.get(c.cluster) < CLUSTER_LINES)
      .sort((x, y) => state.rank.get(x.cluster) - state.rank.get(y.cluster))
      .forEach((c) => lines.push({ x: c.eta, name: `η ${c.cluster}`, colour: colour(c.cluster) }));
  } else {
    const w = src ? src.epsilon_window : a && a.epsilon_window;
    (w || []).forEach((v, k) => { if (v !== null) lines.push({ x: v, name: `ε${k + 1}`, colour: "#000" }); });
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
  // the largest clusters first, with their own legend entry and colour; the others as thin grey curves
  const order = [...state.rank.keys()];
  order.forEach((k) => {
    const cl = [], ct = [];
    byValue.forEach((list, x) => { cl.push([x, mean(list, "cluster_errors", k)]); ct.push([x, mean(list, "controller_errors", k)]); });
    const own = state.rank.get(k) < LEGEND_CLUSTERS;
    const c = clusters[k];
    const name = `cluster ${k}` + (state.network && state.network.labels ? ` {${c.slice(0, 2).map((i) => state.network.labels[i]).join(",")}${c.length > 2 ? ",…" : ""}}` : "");
    series.push({ label: name, colour: own ? colour(k) : REST_GREY, points: cl, markers: own, legend: own });
    if (ct.some((p) => Number.isFinite(p[1])))
      series.push({ label: `controller ${k}`, colour: own ? colour(k) : REST_GREY, dash: "5 3", points: ct, legend: own });
  });
  const range = sweptRange();
  const others = Math.max(0, order.length - LEGEND_CLUSTERS);
  const unlabelled = lineChart($("#sweep"), {
    series, logy: true, vlines: predictedLines(param), xdomain: range,
    othersLabel: `${others} more clusters`,
    xlabel: param === "eta" ? "η (pinning strength)" : "ε (coupling strength)", ylabel: "time-averaged error",
    title: "cluster (solid) and controller (dashed) errors; predicted thresholds dashed vertical (cf. Fig. 3(d), 4(d))",
  });
  const note = [];
  if (unlabelled.length) note.push("thresholds not labelled in the chart: " + unlabelled.map((v) => `${v.names.join(", ")} ${fmt(v.x)}`).join(" · "));
  if (order.length > CLUSTER_LINES && param === "eta") note.push(`η per cluster (eq. 29) drawn for the ${CLUSTER_LINES} largest clusters; the cluster list has every cluster's`);
  $("#sweep-note").textContent = note.join(". ");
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
  $("#seeds").value = (ex.sweep.seeds || [0]).join(",");
  if (ex.sweep.t_transient) $("#t-transient").value = ex.sweep.t_transient;
  if (ex.sweep.t_measure) $("#t-measure").value = ex.sweep.t_measure;
  await analyse();
}

async function start() {
  const key = sessionStorage.getItem("syncpin-api-key");
  if (key) $("#api-key").value = key;
  // does this API take network.labels? (then the page's labels go with the network); asked once, in the
  // background: requests wait for the answer (state.ready), the page's controls do not
  state.ready = api("/openapi.json").then((spec) => {
    const net = spec.components && spec.components.schemas && spec.components.schemas.Network;
    state.sendLabels = !!(net && net.properties && net.properties.labels);
  }).catch(() => { state.sendLabels = false; });
  $("#api-key").addEventListener("change", () => sessionStorage.setItem("syncpin-api-key", $("#api-key").value));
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
  try {
    const list = await api("/app/examples");
    list.examples.forEach((e) => {
      const o = document.createElement("option");
      o.value = e.name;
      o.textContent = e.title;
      $("#example").appendChild(o);
    });
  } catch (e) { setStatus("#status", String(e.message || e), true); }
  const example = new URLSearchParams(location.search).get("example");
  if (example) await loadExample(example).catch((x) => setStatus("#status", String(x.message || x), true));
}

start();
