// bt-exec's fleet page: every vehicle on one map in its own colour (its route, the track flown, its PoIs, where it
// is), a row for each with its state and a link to its own live view, and the fleet's timeline (allocations,
// re-allocations, pauses, drop-outs), drawn from the coordinator's document (GET api/v1/fleet, asked every second).
// The map is the live view's approach (executive/api/page/view.js), kept apart from it: its own Web Mercator
// projection, no tiles needed, ?tiles=URL with {z}/{x}/{y} for a background where the viewer has the internet.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const DOCUMENT = "api/v1/fleet";
  const SVGNS = "http://www.w3.org/2000/svg";
  const TILES = new URLSearchParams(location.search).get("tiles");
  const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
    "#17becf"];  // executive/fleet/view.py's PALETTE
  const POLL_MS = 1000;
  let token = null, lastText = null, doc = null;

  function readToken() {
    const m = location.hash.match(/token=([^&]+)/);
    if (m) {
      sessionStorage.setItem("bt-exec-fleet-token", decodeURIComponent(m[1]));
      history.replaceState(null, "", location.pathname + location.search);
    }
    return sessionStorage.getItem("bt-exec-fleet-token");
  }
  function setConn(kind, text) {
    const e = $("connection");
    e.className = "conn-" + kind;
    e.textContent = text;
  }
  function showSignin() {
    const form = $("signin");
    form.hidden = false;
    form.onsubmit = (ev) => {
      ev.preventDefault();
      sessionStorage.setItem("bt-exec-fleet-token", $("token").value.trim());
      location.reload();
    };
  }

  async function poll() {
    try {
      const r = await fetch(DOCUMENT, {headers: token ? {"Authorization": "Bearer " + token} : {}, cache: "no-store"});
      if (r.status === 401) { setConn("lost", "token needed"); showSignin(); return; }
      if (!r.ok) throw new Error("HTTP " + r.status);
      const text = await r.text();
      setConn("live", "live");
      if (text !== lastText) {
        lastText = text;
        doc = JSON.parse(text);
        render();
      }
    } catch (e) {
      setConn("lost", "no answer from the coordinator: retrying");
    }
    setTimeout(poll, POLL_MS);
  }

  function colour(v, i) { return v.color || PALETTE[i % PALETTE.length]; }
  function stateText(s) { return String(s || "unknown").replace(/_/g, " "); }
  function dropped(v) { return v.state === "dropped_out"; }
  // Where it is, or for a vehicle whose position is not known now, the last point of its track.
  function where(v) {
    if (v.predicted) return v.predicted.position;  // unheard: where its dead reckoning puts it
    if (v.position) return v.position;
    const t = v.track || [];
    return t.length ? t[t.length - 1] : null;
  }

  function render() {
    const name = doc.name || "bt-exec fleet";
    document.title = "bt-exec fleet: " + name;
    $("title").textContent = name;
    const vehicles = doc.vehicles || [];
    const by = {};
    vehicles.forEach((v) => { by[v.state] = (by[v.state] || 0) + 1; });
    $("counts").textContent = vehicles.length + " vehicles: " +
      Object.entries(by).map(([s, n]) => n + " " + stateText(s)).join(", ");
    renderMap(vehicles);
    renderTable(vehicles);
    renderTimeline(doc.events || []);
  }

  // -- the map ---------------------------------------------------------------------------------------------------
  function merc(lat, lon) {
    const s = Math.sin(lat * Math.PI / 180);
    return [(lon + 180) / 360, 0.5 - Math.log((1 + s) / (1 - s)) / (4 * Math.PI)];
  }
  function el(tag, attrs, parent, text) {
    const e = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (text != null) e.textContent = text;
    if (parent) parent.append(e);
    return e;
  }

  function renderMap(vehicles) {
    const svg = $("map");
    const W = 800, H = 560;
    svg.textContent = "";
    const pts = [];
    for (const v of vehicles) {
      (v.route || []).forEach((p) => pts.push(p));
      (v.track || []).forEach((p) => pts.push(p));
      (v.pois || []).forEach((p) => pts.push([p.lat, p.lon]));
      if (v.home) pts.push(v.home);
      const w = where(v);
      if (w) pts.push(w);
    }
    if (!pts.length) {
      el("text", {x: W / 2, y: H / 2, "text-anchor": "middle"}, svg, "no position yet");
      return;
    }
    const ws = pts.map((p) => merc(p[0], p[1]));
    const x0 = Math.min(...ws.map((w) => w[0])), x1 = Math.max(...ws.map((w) => w[0]));
    const y0 = Math.min(...ws.map((w) => w[1])), y1 = Math.max(...ws.map((w) => w[1]));
    const worldM = 40075016.7 * Math.cos(pts[0][0] * Math.PI / 180);  // metres per world unit here
    const span = Math.max(x1 - x0, y1 - y0, 60 / worldM);
    const scale = Math.min(W / Math.max(x1 - x0, span * 0.3), H / Math.max(y1 - y0, span * 0.3)) / 1.12;
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
    const P = (lat, lon) => { const w = merc(lat, lon); return [W / 2 + (w[0] - cx) * scale, H / 2 + (w[1] - cy) * scale]; };
    const line = (points) => points.map((p) => P(p[0], p[1]).map((c) => c.toFixed(1)).join(",")).join(" ");
    if (TILES) drawTiles(svg, scale, cx, cy, W, H);
    // Routes, tracks and PoIs under every vehicle's mark: a mark is never hidden by another's route.
    vehicles.forEach((v, i) => {
      const c = colour(v, i);
      const g = el("g", {class: "vehicle" + (dropped(v) ? " dropped" : ""), "data-vehicle": v.name,
        "data-state": v.state || ""}, svg);
      if ((v.route || []).length) el("polyline", {points: line(v.route), class: "route", stroke: c}, g);
      if ((v.track || []).length) {
        el("polyline", {points: line(v.track), class: "track", stroke: c, "data-points": v.track.length}, g);
      }
      for (const poi of v.pois || []) {
        const [x, y] = P(poi.lat, poi.lon);
        const pg = el("g", {class: "poi" + (poi.reached ? " reached" : ""), "data-poi": poi.n}, g);
        el("circle", {cx: x, cy: y, r: 8, stroke: c, style: poi.reached ? "fill:" + c + ";fill-opacity:.35" : ""}, pg);
        el("text", {x: x, y: y}, pg, String(poi.n));
      }
      if (v.home) {
        const [x, y] = P(v.home[0], v.home[1]);
        const h = el("g", {class: "home"}, g);
        el("rect", {x: x - 7, y: y - 7, width: 14, height: 14, style: "fill:" + c}, h);
        el("text", {x: x, y: y}, h, "H");
      }
    });
    const pxPerM = scale / worldM;
    vehicles.forEach((v, i) => {
      const w = where(v);
      if (!w) return;
      const c = colour(v, i);
      const [x, y] = P(w[0], w[1]);
      const g = el("g", {class: "mark" + (dropped(v) ? " dropped" : "") + (v.predicted ? " predicted" : ""),
        id: "mark-" + v.name, "data-vehicle": v.name}, svg);
      if (v.predicted) {  // unheard: its predicted place, the circle its uncertainty, a line from where last heard
        const t = v.track || [];
        const last = v.position || (t.length ? t[t.length - 1] : null);
        if (last) {
          const [lx, ly] = P(last[0], last[1]);
          el("line", {x1: lx, y1: ly, x2: x, y2: y, class: "reckoned", stroke: c}, g);
        }
        el("circle", {cx: x, cy: y, r: Math.max(9, v.predicted.spread_m * pxPerM), class: "spread", stroke: c,
          fill: c, "data-spread-m": v.predicted.spread_m}, g);
      }
      if (dropped(v)) {  // dropped out: a cross at its last place (or its predicted one)
        el("circle", {cx: x, cy: y, r: 9, class: "marker", fill: "#fff", stroke: c}, g);
        el("line", {x1: x - 6, y1: y - 6, x2: x + 6, y2: y + 6, class: "cross", stroke: c}, g);
        el("line", {x1: x - 6, y1: y + 6, x2: x + 6, y2: y - 6, class: "cross", stroke: c}, g);
      } else {
        el("circle", {cx: x, cy: y, r: 8, class: "marker", fill: c}, g);
      }
      const label = v.name + (v.predicted ? " (predicted, \u00b1" + Math.round(v.predicted.spread_m) + " m, heard " +
        Math.round(v.predicted.heard_s) + " s ago)" : dropped(v) ? " (dropped out)" :
        v.state && v.state !== "flying" ? " (" + stateText(v.state) + ")" : "");
      el("text", {x: x + 12, y: y - 10, class: "label", fill: c}, g, label);
      el("title", {}, g, v.name + ": " + stateText(v.state) + (v.reason ? ": " + v.reason : ""));
    });
    // the scale bar: 1, 2 or 5 times a power of ten, near 120 px
    const target = 120 / pxPerM;
    const pow = Math.pow(10, Math.floor(Math.log10(target)));
    const len = [5, 2, 1].map((k) => k * pow).find((m) => m <= target) || pow;
    const s = el("g", {class: "scale"}, svg);
    el("line", {x1: 12, y1: H - 14, x2: 12 + len * pxPerM, y2: H - 14}, s);
    el("text", {x: 12, y: H - 20}, s, len >= 1000 ? len / 1000 + " km" : len + " m");
  }

  function drawTiles(svg, scale, cx, cy, W, H) {
    const z = Math.max(0, Math.min(19, Math.floor(Math.log2(scale / 256))));
    const n = Math.pow(2, z), size = scale / n;
    const left = cx - W / 2 / scale, top = cy - H / 2 / scale;
    const tx0 = Math.floor(left * n), ty0 = Math.floor(top * n);
    const tx1 = Math.floor((left + W / scale) * n), ty1 = Math.floor((top + H / scale) * n);
    if ((tx1 - tx0 + 1) * (ty1 - ty0 + 1) > 64) return;
    for (let x = tx0; x <= tx1; x++) {
      for (let y = ty0; y <= ty1; y++) {
        const href = TILES.replace("{z}", z).replace("{x}", x).replace("{y}", y);
        el("image", {href: href, x: (x / n - left) * scale, y: (y / n - top) * scale, width: size + 0.5, height: size + 0.5}, svg);
      }
    }
  }

  // -- the vehicles --------------------------------------------------------------------------------------------
  function renderTable(vehicles) {
    const body = $("vehicles").querySelector("tbody");
    body.textContent = "";
    vehicles.forEach((v, i) => {
      const tr = document.createElement("tr");
      tr.dataset.vehicle = v.name;
      if (dropped(v)) tr.className = "dropped";
      const cell = () => { const td = document.createElement("td"); tr.append(td); return td; };
      const sw = document.createElement("span");
      sw.className = "swatch";
      sw.style.background = colour(v, i);
      cell().append(sw);
      const name = cell();
      const link = document.createElement(v.page ? "a" : "span");
      link.className = "name";
      link.textContent = v.name;
      if (v.page) { link.href = v.page; link.target = "_blank"; link.rel = "noopener"; link.title = "its own live view"; }
      name.append(link);
      const st = cell();
      const badge = document.createElement("span");
      badge.className = "state s-" + (v.state || "unknown");
      badge.textContent = stateText(v.state);
      st.append(badge);
      if (v.reason) {
        const r = document.createElement("span");
        r.className = "reason";
        r.textContent = v.reason;
        st.append(r);
      }
      const pois = v.pois || [];
      cell().textContent = pois.length ? pois.filter((p) => p.reached).length + " of " + pois.length : "-";
      cell().textContent = v.position && v.position[2] != null ? Number(v.position[2]).toFixed(1) + " m" : "-";
      body.append(tr);
    });
  }

  // -- the timeline, the newest first ----------------------------------------------------------------------------
  function renderTimeline(events) {
    const list = $("timeline");
    list.textContent = "";
    for (const e of events.slice(-500).reverse()) {
      const li = document.createElement("li");
      li.className = "k-" + (e.kind || "event");
      const at = e.time != null ? new Date(e.time * 1000).toISOString().substring(11, 19) : "--:--:--";
      li.textContent = at + "  " + (e.kind || "event") + ": " + e.message;
      list.append(li);
    }
  }

  token = readToken();
  window.addEventListener("hashchange", () => { if (/token=/.test(location.hash)) { readToken(); location.reload(); } });
  poll();
})();
