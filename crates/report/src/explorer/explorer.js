// The explorer page's own script (crates/report/src/explorer/mod.rs writes the page): reads the
// embedded data, draws the linked Vega-Lite views and the records table, and, opened with
// `?test`, measures itself for the headless-browser test (tests/command_line/explorer.rs).
"use strict";

const errors = [];
window.addEventListener("error", (e) => errors.push(String(e.message || e)));
window.addEventListener("unhandledrejection", (e) => errors.push(String(e.reason)));
const consoleError = console.error.bind(console);
console.error = (...args) => { errors.push(args.map(String).join(" ")); consoleError(...args); };

const data = JSON.parse(document.getElementById("fre-data").textContent);
const params = data.params.map((p) => p.name);
const shown = data.shown.map((c) => c.name);
const front = new Set(data.front);
const E = shown[0], EPS = shown[1];

// The drawn records, one object each.
const drawn = data.rows.map((r) => {
  const o = { index: r.index };
  params.forEach((p, k) => (o[p] = r.values[k]));
  shown.forEach((c, k) => (o[c] = r.shown[k]));
  o.regime = r.regime;
  o.on_front = front.has(r.index);
  return o;
});

const label = (name, unit) => (unit && unit !== "–" ? `${name} (${unit})` : name);
const fmt = (v) => (v === null || v === undefined || Number.isNaN(v) ? "–"
  : typeof v === "number" ? (Number.isInteger(v) ? String(v) : v.toPrecision(5)) : String(v));

document.getElementById("title").textContent = `fre explorer: ${data.name}`;
document.getElementById("about").textContent = data.description;
// 2 → "2nd", 11 → "11th", 23 → "23rd".
function ordinal(n) {
  const tens = n % 100, ones = n % 10;
  const suffix = tens >= 11 && tens <= 13 ? "th" : ({ 1: "st", 2: "nd", 3: "rd" }[ones] || "th");
  return `${n}${suffix}`;
}
const sampled = data.stride > 1
  ? `drawn: ${drawn.length.toLocaleString("en")} of them (every ${ordinal(data.stride)} in the order they ran, and every point on the front)`
  : `drawn: all ${drawn.length.toLocaleString("en")}`;
const counts = document.getElementById("counts");
counts.textContent = `${data.total.toLocaleString("en")} records; ${sampled}; ${data.front.length} on the front of the feasible runs.`;
if (data.grid && data.grid.every > 1) {
  const [x, y] = data.grid.map.map((k) => data.grid.axes[k].param);
  counts.append(` The regime map is drawn at a coarser level: every ${ordinal(data.grid.every)} value of ${x} and ${y}, ` +
    `${data.grid.drawn_cells.toLocaleString("en")} of its ${data.grid.map_cells.toLocaleString("en")} cells a slice (the records have them all).`);
}
if (data.records_file) {
  const a = document.createElement("a");
  a.href = data.records_file;
  a.download = data.records_file;
  a.textContent = `the full records (${data.records_file}, beside this page)`;
  counts.append(" Download ", a, ".");
}

const tooltip = [{ field: "index", type: "quantitative" }]
  .concat(params.map((p) => ({ field: p, type: "quantitative", format: ".5~g" })))
  .concat(shown.map((c) => ({ field: c, type: "quantitative", format: ".5~g" })))
  .concat([{ field: "regime", type: "nominal" }, { field: "on_front", type: "nominal" }]);
// The regimes' colours are the figures' (regimes.png), given with the data in Regime::ALL's order.
const regimeColour = { field: "regime", type: "nominal", scale: { domain: data.regimes, range: data.regime_colours } };

const views = [];
const grid = data.grid;
const specParams = [];
let mapAxes = [];
if (grid) {
  const [x, y] = grid.map;
  mapAxes = [grid.axes[x].param, grid.axes[y].param];
}
// The scatter, filtered by the map's cell selection (when there is a map).
views.push({
  name: "pareto",
  title: "Effort vs accuracy (drag to brush)",
  width: 460, height: 360,
  data: { name: "drawn" },
  transform: grid ? [{ filter: { param: "cell", empty: true } }] : [],
  params: [{ name: "brush", select: { type: "interval", encodings: ["x", "y"] } }],
  mark: { type: "point", filled: true, size: 28, opacity: 0.75 },
  encoding: {
    x: { field: E, type: "quantitative", scale: { zero: false }, title: label("E_ctrl", "J") },
    y: { field: EPS, type: "quantitative", scale: { zero: false }, title: label("ε_ω", "rad/s") },
    color: regimeColour,
    shape: { field: "on_front", type: "nominal", scale: { domain: [false, true], range: ["circle", "diamond"] }, title: "on the front" },
    tooltip,
  },
});
let cells = [];
// Each slice control: its signal's name and its axis.
const sliceControls = [];
if (grid) {
  // Every grid point, from its regime code; the map shows the slice the controls choose.
  const n = grid.axes.map((a) => a.values.length);
  const total = n.reduce((a, b) => a * b, 1);
  cells = new Array(total);
  for (let i = 0; i < total; i++) {
    const o = { regime: data.regimes[grid.codes.charCodeAt(i) - 48] };
    let rest = i;
    for (let k = n.length - 1; k >= 0; k--) {
      o[grid.axes[k].param] = grid.axes[k].values[rest % n[k]];
      rest = Math.floor(rest / n[k]);
    }
    cells[i] = o;
  }
  const others = grid.axes.filter((a) => !mapAxes.includes(a.param));
  const sliceFilters = others.map((a) => {
    const name = `slice_${a.param.replace(/[^A-Za-z0-9_]/g, "_")}`;
    const k = grid.axes.indexOf(a);
    sliceControls.push({ name, axis: a });
    specParams.push({
      name,
      value: a.values[grid.slice[k]],
      bind: { input: "select", options: a.values, name: label(a.param, a.unit) + " " },
    });
    return { filter: `datum[${JSON.stringify(a.param)}] === ${name}` };
  });
  const [ax, ay] = [grid.axes[grid.map[0]], grid.axes[grid.map[1]]];
  views.push({
    name: "regimes",
    title: others.length ? "Regime map at the slice chosen below" : "Regime map",
    width: 420, height: 360,
    data: { name: "cells" },
    transform: sliceFilters,
    params: [{ name: "cell", select: { type: "point", fields: mapAxes, toggle: "event.shiftKey" } }],
    mark: { type: "rect", stroke: "white", strokeWidth: 0.3 },
    encoding: {
      x: { field: ax.param, type: "ordinal", title: label(ax.param, ax.unit), axis: { labelOverlap: true, format: ".4~g" } },
      y: { field: ay.param, type: "ordinal", title: label(ay.param, ay.unit), sort: "descending", axis: { labelOverlap: true, format: ".4~g" } },
      color: regimeColour,
      opacity: { condition: { param: "cell", empty: true, value: 1 }, value: 0.35 },
      tooltip: grid.axes.map((a) => ({ field: a.param, type: "quantitative", format: ".5~g" })).concat([{ field: "regime", type: "nominal" }]),
    },
  });
}

const spec = {
  $schema: "https://vega.github.io/schema/vega-lite/v6.json",
  params: specParams,
  hconcat: views,
  datasets: { drawn, cells },
  resolve: { scale: { color: "shared" } },
  config: { view: { stroke: null } },
};

// The table: the drawn records the brush and the map's cells select.
const table = document.getElementById("records");
const tableCount = document.getElementById("table-count");
const TABLE_ROWS = 200;
function inRanges(r, store) {
  // An interval selection's store: one entry, its fields and [lo, hi] per field.
  return store.every((s) => s.fields.every((f, k) => {
    const [lo, hi] = s.values[k];
    const v = r[f.field];
    return v >= Math.min(lo, hi) && v <= Math.max(lo, hi);
  }));
}
function inCells(r, store) {
  return store.length === 0 || store.some((s) => s.fields.every((f, k) => r[f.field] === s.values[k]));
}
function selectedRows(view) {
  const brush = view.data("brush_store");
  const cell = grid ? view.data("cell_store") : [];
  return drawn.filter((r) => inCells(r, cell) && inRanges(r, brush));
}
// Text for innerHTML: whatever a name holds is shown, never parsed.
function esc(text) {
  return String(text).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}
function drawTable(rows) {
  const cols = ["index"].concat(params, shown, ["regime"]);
  const units = Object.fromEntries(data.params.concat(data.shown).map((c) => [c.name, c.unit]));
  const head = "<tr>" + cols.map((c) => `<th>${esc(label(c, units[c]))}</th>`).join("") + "</tr>";
  const body = rows.slice(0, TABLE_ROWS).map((r) =>
    "<tr>" + cols.map((c) => `<td>${esc(fmt(r[c]))}</td>`).join("") + "</tr>").join("");
  table.innerHTML = head + body;
  table.dataset.rows = String(rows.length);
  tableCount.textContent = `(${rows.length.toLocaleString("en")} of the ${drawn.length.toLocaleString("en")} drawn` +
    (rows.length > TABLE_ROWS ? `; the first ${TABLE_ROWS} shown)` : ")");
}

// The scenegraph's mark named `name` (a unit view's marks are `<view>_marks`).
function markNamed(view, name) {
  let found = null;
  (function walk(node) {
    if (!node || found) return;
    if (node.marktype && node.name === name) found = node;
    (node.items || []).forEach((item) => (item.items || []).forEach(walk));
  })(view.scenegraph().root);
  return found;
}

// The number of marks a named unit view drew.
function marksOf(view, name) {
  const mark = markNamed(view, name);
  return mark ? mark.items.length : 0;
}

// Drags the pointer across the plot of the mark named `name`, from and to fractions of its
// width and height, as a user's brush would: the events Vega listens to, on its canvas.
async function drag(view, name, from, to) {
  const mark = markNamed(view, name);
  let g = mark.group, x = 0, y = 0;
  const [w, h] = [g.width, g.height];
  for (; g; g = g.mark && g.mark.group) { x += g.x || 0; y += g.y || 0; }
  const [ox, oy] = view.origin();
  const canvas = view.container().querySelector("canvas");
  const rect = canvas.getBoundingClientRect();
  const at = ([fx, fy]) => ({ clientX: rect.left + ox + x + fx * w, clientY: rect.top + oy + y + fy * h });
  const send = (type, p, buttons) => {
    const init = { bubbles: true, cancelable: true, view: window, button: 0, buttons, ...at(p) };
    canvas.dispatchEvent(type.startsWith("pointer")
      ? new PointerEvent(type, { ...init, pointerId: 1, isPrimary: true, pointerType: "mouse" })
      : new MouseEvent(type, init));
  };
  // Vega picks the item under the pointer as it moves: hover first, then press.
  send("pointermove", from, 0); send("mousemove", from, 0);
  send("pointerdown", from, 1); send("mousedown", from, 1);
  const steps = 8;
  for (let k = 1; k <= steps; k++) {
    const p = [from[0] + (to[0] - from[0]) * k / steps, from[1] + (to[1] - from[1]) * k / steps];
    send("pointermove", p, 1); send("mousemove", p, 1);
  }
  send("pointerup", to, 0); send("mouseup", to, 0);
  await view.runAsync();
}

vegaEmbed("#views", spec, { actions: { export: true, source: false, compiled: false, editor: false }, renderer: "canvas" })
  .then(async ({ view }) => {
    const update = () => drawTable(selectedRows(view));
    view.addDataListener("brush_store", update);
    if (grid) view.addDataListener("cell_store", update);
    update();
    window.freExplorer = { view, drawn, selectedRows: () => selectedRows(view).length };
    if (new URLSearchParams(location.search).has("test")) {
      const before = Number(table.dataset.rows);
      const marks = marksOf(view, "pareto_marks");
      const mapMarks = grid ? marksOf(view, "regimes_marks") : 0;
      // A scripted brush: a drag over the scatter's left half.
      await drag(view, "pareto_marks", [0.02, 0.02], [0.5, 0.98]);
      const after = Number(table.dataset.rows);
      const mapCells = grid ? grid.axes[grid.map[0]].values.length * grid.axes[grid.map[1]].values.length : 0;
      // Each slice control moved to its axis's last value: the map then draws that slice's
      // cells, every one of them.
      let slices = 0, sliceOk = true;
      for (const { name, axis } of sliceControls) {
        const last = axis.values[axis.values.length - 1];
        await view.signal(name, last).runAsync();
        const m = markNamed(view, "regimes_marks");
        sliceOk = sliceOk && m.items.length === mapCells && m.items.every((it) => it.datum[axis.param] === last);
        slices += 1;
      }
      // `executed`: whether any script a study's text carried ran (tests/command_line/explorer.rs
      // puts `window.frePwned = true` in hostile names and descriptions).
      const executed = window.frePwned === true;
      const result = { errors, total: data.total, drawn: drawn.length, marks, mapMarks, mapCells, before, after, slices, sliceOk, executed, title: document.getElementById("title").textContent };
      const pre = document.createElement("pre");
      pre.id = "fre-test";
      pre.textContent = JSON.stringify(result);
      document.body.append(pre);
    }
  })
  .catch((e) => {
    errors.push(String(e));
    const pre = document.createElement("pre");
    pre.id = "fre-test";
    pre.textContent = JSON.stringify({ errors });
    document.body.append(pre);
  });
