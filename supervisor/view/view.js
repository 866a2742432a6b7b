// The live view's page: polls /api/state about 12 times a second for what changed (the plot
// rows it has not got yet, by id) and redraws. The server keeps the full-rate figures; the plots
// get 50 Hz of simulated time.
"use strict";

const POLL_MS = 50;          // a fetch started every 50 ms: 20 updates a second when the machine lets it
const MAX_ROWS = 15000;      // as the server's ring
const rows = { t: [], cart: [], joint: [], command: [], wrench: [], diag: [], latency: [], owner: [] };
let since = 0;
let updates = 0;
const updateTimes = [];
const graphs = {};
let last = null;

const $ = (id) => document.getElementById(id);
const fmt = (v, digits = 3) => (v === null || v === undefined || !isFinite(v) ? "-" : Number(v).toPrecision(digits));

function append(r) {
  const n = r.t.length;
  for (let i = 0; i < n; ++i) {
    rows.t.push(r.t[i]);
    rows.cart.push(r.cart_um[i]);
    rows.joint.push(r.joint[i]);
    rows.command.push(r.command[i]);
    rows.wrench.push(r.wrench[i]);
    rows.diag.push(r.diag[i]);
    rows.latency.push(r.latency_us[i]);
    rows.owner.push(r.owner[i]);
  }
  const extra = rows.t.length - MAX_ROWS;
  if (extra > 0) for (const k of Object.keys(rows)) rows[k].splice(0, extra);
  since = r.next_id;
  return n;
}

// Dygraph rows [t, v0, v1, ...] of one series of vectors, scaled, padded to its widest row.
function table(series, scale) {
  let width = 0;
  for (const v of series) width = Math.max(width, v ? v.length : 0);
  const data = new Array(series.length);
  for (let i = 0; i < series.length; ++i) {
    const row = [rows.t[i]];
    const v = series[i] || [];
    for (let j = 0; j < width; ++j) row.push(j < v.length && v[j] !== null ? v[j] * scale : null);
    data[i] = row;
  }
  return { data, width };
}

function draw(id, data, labels, extra = {}) {
  if (data.length === 0) return;
  const opts = Object.assign({ labels, legend: "always", labelsSeparateLines: false, connectSeparatedPoints: false,
                               strokeWidth: 1.2, xlabel: extra.xlabel || "t (s)", labelsDivWidth: 300 }, extra);
  delete opts.xlabel_;
  const g = graphs[id];
  if (!g || g.__labels !== labels.join("|")) {
    if (g) g.destroy();
    graphs[id] = new Dygraph($(id), data, opts);
    graphs[id].__labels = labels.join("|");
  } else {
    g.updateOptions({ file: data });
  }
}

function names(prefix, n) {
  const out = ["t"];
  for (let i = 1; i <= n; ++i) out.push(prefix + i);
  return out;
}

function redraw(s) {
  draw("plot-cart", rows.t.map((t, i) => [t, rows.cart[i]]), ["t", "|e_p| µm"]);
  const j = table(rows.joint, 1e3);
  draw("plot-joint", j.data, names("q", j.width));
  const c = table(rows.command, 1);
  draw("plot-cmd", c.data, names("u", c.width));
  draw("plot-wrench", table(rows.wrench, 1).data, ["t", "Fx", "Fy", "Fz", "Mx", "My", "Mz"]);
  // Each law has internals of its own: the current owner's rows only.
  const d = table(rows.diag.map((v, i) => (rows.owner[i] === s.diag_owner ? v : [])), 1);
  if (d.width > 0) {
    const labels = ["t"];
    for (let i = 0; i < d.width; ++i) labels.push(s.diag_names[i] || "diag" + i);
    draw("plot-diag", d.data, labels);
  }
  const bins = s.latency_us.bins;
  if (bins.length > 0) {
    const step = Math.pow(10, 1 / s.latency_us.bins_per_decade);
    // A bar per bin: its left edge up, its right edge down.
    const data = [];
    for (const [edge, count] of bins) {
      data.push([edge, 0], [edge, count], [edge * step, count], [edge * step, 0]);
    }
    draw("plot-latency", data, ["µs", "samples"], { xlabel: "round trip (µs)", fillGraph: true,
                                                     axes: { x: { logscale: true } } });
  }
}

function text(id, v) {
  const e = $(id);
  if (e.textContent !== String(v)) e.textContent = v;
}

function fill(tableId, list, cells) {
  const body = $(tableId).tBodies[0];
  const html = list.map((x) => "<tr>" + cells(x).map((c) => "<td>" + escape(String(c)) + "</td>").join("") + "</tr>").join("");
  if (body.__html !== html) {
    body.innerHTML = html;
    body.__html = html;
  }
}

function escape(s) {
  return s.replace(/[&<>"]/g, (ch) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[ch]));
}

function show(s) {
  text("run", s.run);
  text("mode", s.mode);
  text("sim-time", s.sim_time.toFixed(3));
  text("duration", s.duration > 0 ? s.duration.toFixed(3) : "?");
  $("progress-bar").style.width = (s.duration > 0 ? Math.min(100, (100 * s.sim_time) / s.duration) : 0) + "%";
  text("samples", s.samples);
  $("samples").dataset.exact = String(s.samples);
  text("expected", s.expected_samples || "?");
  text("lost", s.lost_samples);
  text("owner", s.owner || "-");
  $("owner").dataset.exact = s.owner;
  const flags = [];
  if (s.flags.safe_stop) flags.push("SAFE STOP");
  if (s.flags.failover) flags.push("FAILOVER");
  if (s.flags.saturated) flags.push("saturated");
  $("flags").innerHTML = flags.map((f) => '<span class="flag">' + f + "</span>").join(" ");
  text("rmse", fmt(s.rmse_cartesian_m * 1e6, 6));
  $("rmse").dataset.exact = String(s.rmse_cartesian_m);
  text("max-cart", fmt(s.max_cartesian_error_m * 1e6, 4));
  text("metric-samples", s.metric_samples);
  text("rmse-joint", fmt(s.rmse_joint, 4));
  text("mse-cart", fmt(s.mse_cartesian_m * 1e6, 4));
  text("mse-joint", fmt(s.mse_joint, 4));
  text("lat-p50", fmt(s.latency_us.p50, 4));
  text("lat-p99", fmt(s.latency_us.p99, 4));
  text("lat-max", fmt(s.latency_us.max, 4));
  text("lat-n", s.latency_us.samples);
  text("diag-owner", s.diag_owner || "-");

  // The controllers seen on the command topic, to swap to.
  const sel = $("swap-select");
  const have = Array.from(sel.options).map((o) => o.value).join("|");
  const want = s.controllers.map((c) => c.name).join("|");
  if (have !== want) {
    const keep = sel.value;
    sel.innerHTML = s.controllers.map((c) => '<option value="' + escape(c.name) + '">' + escape(c.name + " (" + c.law + ")") + "</option>").join("");
    if (want.split("|").includes(keep)) sel.value = keep;
  }
  $("verbs").classList.toggle("hidden", !s.verbs);

  const ev = s.events.slice(-60).reverse();
  const html = ev.map((e) => "<li>t=" + e.t.toFixed(3) + " " + escape(e.what) + "</li>").join("");
  if ($("events").__html !== html) {
    $("events").innerHTML = html;
    $("events").__html = html;
    $("events").start = s.event_count;
  }
  fill("nodes", s.nodes, (n) => [n.name, n.role, n.state, n.vendor, n.sim_time.toFixed(2), n.message]);
  fill("controllers", s.controllers, (c) => [c.name, c.law, c.strength, c.state, c.compute_us.toFixed(1)]);

  if (s.summary) {
    const m = s.summary;
    $("summary").classList.remove("hidden");
    $("summary").classList.toggle("bad", !m.ok);
    $("summary-ok").innerHTML = m.ok ? '<span class="ok">ok</span>' : '<span class="notok">NOT ok</span>';
    const reasons = (m.verdict && m.verdict.reasons) || [];
    $("summary-reasons").textContent = reasons.join("; ");
    text("summary-rmse", fmt(m.rmse_cartesian_m * 1e6, 6));
    $("summary-rmse").dataset.exact = String(m.rmse_cartesian_m);
    text("summary-samples", m.samples);
    $("summary-samples").dataset.exact = String(m.samples);
    text("summary-rmse-joint", fmt(m.rmse_joint, 4));
    if (m.latency_us) text("summary-latency", fmt(m.latency_us.p50, 4) + " / " + fmt(m.latency_us.p99, 4));
    const match = m.rmse_cartesian_m === s.rmse_cartesian_m && m.samples === s.samples;
    $("summary-match").innerHTML = match ? '<span class="ok">yes</span>' : '<span class="notok">no</span>';
    text("summary-swaps", "swaps: " + (m.swaps || []).map((w) => w.from + " -> " + w.to + " at t=" + Number(w.time_s).toFixed(3) +
                                                          (w.requested ? " (requested)" : " (scheduled)")).join(", "));
  }
}

function request() {
  return fetch("/api/state?since=" + since, { cache: "no-store" }).then((res) => res.json());
}
const sleep = (ms) => new Promise((done) => setTimeout(done, ms));

// One fetch in flight while the last answer is drawn: an update costs the longer of the two, not
// their sum (on a loaded 2-core machine each took 30-60 ms in headless Chromium).
async function poll() {
  let next = request();
  let started = performance.now();
  for (;;) {
    let s;
    try {
      s = await next;
    } catch (e) {
      text("verb-result", "the view does not answer: " + e);
      await sleep(500);
      next = request();
      continue;
    }
    const fetched = performance.now();
    const fetchMs = fetched - started;
    const added = append(s.rows);  // moves `since` on: the next request asks for what follows
    started = performance.now();
    next = sleep(Math.max(0, POLL_MS - fetchMs)).then(request);
    show(s);
    const shown = performance.now();
    if (added > 0 || !last) redraw(s);
    last = s;
    ++updates;
    const now = performance.now();
    window.__timing = { fetch: fetchMs, show: shown - fetched, plots: now - shown };
    updateTimes.push(now);
    while (updateTimes.length > 0 && updateTimes[0] < now - 2000) updateTimes.shift();
    text("refresh-hz", (updateTimes.length / 2).toFixed(1));
    text("updates", updates);
    text("update-ms", (now - fetched).toFixed(0));
    // Let the browser paint before the next answer is handled.
    await sleep(0);
  }
}

async function verb(path, body) {
  $("verb-result").textContent = path + " ...";
  try {
    const res = await fetch(path, { method: "POST", headers: { "Content-Type": "application/json", "X-HIL-View": "1" }, body: JSON.stringify(body || {}) });
    const r = await res.json();
    $("verb-result").textContent = (r.ok ? "done: " : "refused: ") + r.message;
  } catch (e) {
    $("verb-result").textContent = "failed: " + e;
  }
}

$("swap-button").addEventListener("click", () => verb("/api/swap", { to: $("swap-select").value }));
$("inject-button").addEventListener("click", () => verb("/api/inject", {
  force: [Number($("inject-fx").value), Number($("inject-fy").value), Number($("inject-fz").value)],
  torque: [0, 0, 0],
  duration: Number($("inject-duration").value),
}));
$("stop-button").addEventListener("click", () => {
  if (window.__noConfirm || confirm("Stop the run? Its results are written as a run that ended early.")) verb("/api/stop");
});
poll();
