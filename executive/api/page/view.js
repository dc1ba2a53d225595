// bt-exec's live view: the tree, the vehicle, the map and the timeline, drawn here from the onboard API
// (GET view and track, then the WebSocket stream: the state, then its changes and the events), or from a
// replayed flight (GET recording, or the data a saved page carries). No framework, nothing fetched from elsewhere
// but an optional tile background (?tiles=URL with {z}/{x}/{y}).
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const API = "api/v1";
  const SVGNS = "http://www.w3.org/2000/svg";
  const GPS_FIX = ["no GPS", "no fix", "2D fix", "3D fix", "DGPS", "RTK float", "RTK fixed", "static", "PPP"];
  const EMBEDDED = window.BT_EXEC_DATA || null;
  const TILES = new URLSearchParams(location.search).get("tiles");
  let info = null, doc = null, track = [], events = [], seen = new Set(), token = null;
  let recording = null, checkpoints = [], replayT = null, playing = null;
  let addingPoi = false, confirmAction = null, renderQueued = false;
  let treeNodes = {}, treeEdges = [], projection = null, timelineShown = 0;

  // -- talking to the API ---------------------------------------------------------------------------------------
  function readToken() {
    const m = location.hash.match(/token=([^&]+)/);
    if (m) {
      sessionStorage.setItem("bt-exec-token", decodeURIComponent(m[1]));
      history.replaceState(null, "", location.pathname + location.search);
    }
    return sessionStorage.getItem("bt-exec-token");
  }
  function headers() { return token ? {"Authorization": "Bearer " + token} : {}; }
  async function getJSON(path) {
    const r = await fetch(path, {headers: headers(), cache: "no-store"});
    if (!r.ok) { const e = new Error("HTTP " + r.status); e.status = r.status; throw e; }
    return r.json();
  }
  async function post(path, body) {
    const r = await fetch(path, {method: "POST", headers: Object.assign({"Content-Type": "application/json"},
      headers()), body: JSON.stringify(Object.assign({wait_s: 8}, body || {}))});
    let answer = {};
    try { answer = await r.json(); } catch (_) { /* no JSON: the status says it */ }
    return {status: r.status, answer: answer};
  }
  function setConn(kind, text) {
    const el = $("connection");
    el.className = "conn-" + kind;
    el.textContent = text;
  }

  async function boot() {
    token = readToken();
    if (EMBEDDED) {
      info = EMBEDDED.view;
      recording = EMBEDDED.recording;
      setup();
      startReplay();
      return;
    }
    try {
      info = await getJSON(API + "/view");
    } catch (e) {
      if (e.status === 401) { showSignin("a token is needed to read this API"); setConn("lost", "token needed"); return; }
      setConn("lost", "no answer from bt-exec: retrying");
      setTimeout(boot, 2000);
      return;
    }
    setup();
    if (info.mode === "replay") {
      recording = await getJSON(API + "/recording");
      startReplay();
    } else {
      connect();
    }
  }

  function showSignin(why) {
    const form = $("signin");
    form.hidden = false;
    $("token").title = why;
    form.onsubmit = (ev) => {
      ev.preventDefault();
      sessionStorage.setItem("bt-exec-token", $("token").value.trim());
      location.reload();
    };
  }

  function setup() {
    document.title = "bt-exec: " + (info.mission || "");
    $("title").textContent = info.mission || "bt-exec";
    if (info.writes && !info.authorised) showSignin("sign in with the API token to command the flight");
    if (info.mode === "live" && info.authorised) $("controls").hidden = false;
    const p = info.parameters || {};
    if (p.battery_low_pct) $("mark-low").style.left = p.battery_low_pct + "%";
    if (p.battery_critical_pct) $("mark-critical").style.left = p.battery_critical_pct + "%";
    drawTree();
    setupControls();
    $("tree-size").onclick = () => { $("tree").classList.toggle("actual"); };
  }

  // -- live: the stream -----------------------------------------------------------------------------------------
  let backoff = 500;
  function connect() {
    const url = new URL(API + "/stream", location.href);
    url.protocol = url.protocol === "https:" ? "wss:" : "ws:";
    if (token) url.searchParams.set("token", token);
    const ws = new WebSocket(url);
    ws.onopen = async () => {
      backoff = 500;
      setConn("live", "live");
      try { track = await getJSON(API + "/track"); } catch (_) { track = []; }
      queueRender();
    };
    ws.onmessage = (m) => onMessage(JSON.parse(m.data));
    ws.onclose = () => {
      setConn("lost", "no link to bt-exec: reconnecting");
      setTimeout(connect, backoff);
      backoff = Math.min(backoff * 2, 5000);
    };
  }

  function onMessage(msg) {
    if (msg.type === "state") doc = msg.state;
    else if (msg.type === "changes" && doc) applyChanges(doc, msg.changes);
    else if (msg.type === "events") msg.events.forEach(addEvent);
    if (msg.type !== "events") extendTrack();
    queueRender();
  }

  // The server sends a section whole, or (tree: by node index; telemetry: by field) only what changed.
  function applyChanges(into, changes) {
    for (const [key, value] of Object.entries(changes)) {
      if (key === "tree" && !Array.isArray(value) && into.tree) {
        for (const [i, node] of Object.entries(value)) into.tree[+i] = node;
      } else if (key === "telemetry" && value && into.telemetry) {
        Object.assign(into.telemetry, value);
      } else {
        into[key] = value;
      }
    }
  }

  function extendTrack() {
    const t = doc && doc.telemetry;
    if (!t || t.lat_deg == null || t.lon_deg == null || (t.lat_deg === 0 && t.lon_deg === 0)) return;
    const last = track[track.length - 1];
    if (!last || metres(last[1], last[2], t.lat_deg, t.lon_deg) >= 2) track.push([t.time, t.lat_deg, t.lon_deg]);
  }

  function addEvent(e) {
    if (seen.has(e.n)) return;
    seen.add(e.n);
    events.push(e);
    if (events.length > 400) events.splice(0, events.length - 400);
  }

  // -- replay -----------------------------------------------------------------------------------------------------
  function startReplay() {
    setConn("replay", "replay" + (info.log ? ": " + info.log.split("/").pop() : ""));
    const s = info.summary || recording.summary;
    if (s) $("result").textContent = s.result + ": " + s.reason;
    const frames = recording.frames;
    const slider = $("slider");
    $("replay").hidden = false;
    slider.max = Math.max(0, frames.length - 1);
    slider.value = slider.max;
    slider.oninput = () => seek(+slider.value);
    $("play").onclick = () => {
      if (playing) { clearInterval(playing); playing = null; $("play").textContent = "play"; return; }
      if (+slider.value >= +slider.max) slider.value = 0;
      $("play").textContent = "pause";
      playing = setInterval(() => {
        if (+slider.value >= +slider.max) { $("play").click(); return; }
        slider.value = +slider.value + 1;
        seek(+slider.value);
      }, 60);
    };
    seek(+slider.value);
  }

  function seek(k) {
    const frames = recording.frames;
    if (!frames.length) return;
    const every = 100;  // checkpoints[j]: the state after frames 0 to j * every, made as the slider goes
    let j = Math.floor(k / every);
    while (j > 0 && checkpoints[j] === undefined) j--;
    let state, i;
    if (j > 0) { state = JSON.parse(checkpoints[j]); i = j * every + 1; }
    else { state = JSON.parse(JSON.stringify(frames[0].changes)); i = 1; }
    for (; i <= k; i++) {
      applyChanges(state, frames[i].changes);
      if (i % every === 0 && checkpoints[i / every] === undefined) checkpoints[i / every] = JSON.stringify(state);
    }
    doc = state;
    replayT = frames[k].t;
    track = recording.track.filter((p) => p[0] <= replayT);
    events = recording.events.filter((e) => e.t <= replayT);
    $("replay-time").textContent = "t = " + replayT.toFixed(1) + " s, tick " + frames[k].tick;
    $("timeline").textContent = "";
    timelineShown = 0;
    queueRender();
  }

  // -- drawing ----------------------------------------------------------------------------------------------------
  function queueRender() {
    if (renderQueued) return;
    renderQueued = true;
    setTimeout(() => { renderQueued = false; render(); }, 40);
  }

  function render() {
    if (!doc) return;
    renderVehicle();
    renderTree();
    renderMap();
    renderTimeline();
  }

  function fmt(v, digits, unit) { return v == null ? "-" : Number(v).toFixed(digits) + (unit || ""); }

  function branchNode(branch) {
    return (doc.tree || []).find((n) => n.branch === branch && n.leaf);
  }

  function renderVehicle() {
    const t = doc.telemetry || {};
    const p = doc.progress || {};
    const link = doc.link;
    const rows = [
      ["mode", t.mode || "-"],
      ["armed", t.armed ? "armed" : "disarmed"],
      ["battery", fmt(t.battery_remaining_pct, 0, " %") + (t.battery_voltage_v != null ? " (" + fmt(t.battery_voltage_v, 2, " V") + ")" : "")],
      ["altitude", fmt(t.alt_rel_m, 1, " m")],
      ["GPS", (t.gps_fix_type != null ? (GPS_FIX[t.gps_fix_type] || t.gps_fix_type) : "-") + (t.satellites_visible != null ? ", " + t.satellites_visible + " satellites" : "")],
      ["link", (t.link_ok ? "ok" : "LOST") + (t.heartbeat_age_s != null ? ", heartbeat " + fmt(t.heartbeat_age_s, 1, " s") + " ago" : "") + (t.link_outages ? ", " + t.link_outages + " outages" : "")],
      ["signing", link ? (link.signing ? "signed" + (link.counts ? " (" + link.counts.verified + " verified, " + (link.counts.bad_signature + link.counts.unsigned) + " dropped)" : "") : "unsigned") : "-"],
      ["item", p.current_seq != null ? p.current_seq + (p.items ? " of " + p.items : "") : "-"],
      ["PoIs", p.pois_total != null ? p.pois_reached + " of " + p.pois_total + " reached" + (p.next != null ? ", next " + p.next : "") : "-"],
    ];
    if (p.changes) rows.push(["changes", p.changes + " (added " + (p.added || []).join(", ") + (p.skipped && p.skipped.length ? "; skipped " + p.skipped.join(", ") : "") + ")"]);
    const dl = $("vehicle");
    dl.textContent = "";
    for (const [k, v] of rows) {
      const dt = document.createElement("dt"); dt.textContent = k;
      const dd = document.createElement("dd"); dd.textContent = v; dd.id = "v-" + k.replace(/\W/g, "");
      dl.append(dt, dd);
    }
    $("battery-bar").style.width = Math.max(0, Math.min(100, t.battery_remaining_pct || 0)) + "%";
    const tr = p.transfer;
    $("transfer").hidden = !(tr && tr[1] && tr[0] < tr[1]);
    if (tr && tr[1]) {
      $("transfer-text").textContent = "mission transfer: " + tr[0] + " of " + tr[1] + " items";
      $("transfer-bar").value = tr[0] / tr[1];
    }
    const e = doc.emergency || {};
    const banner = $("banner");
    if (e.in_charge) {
      const node = branchNode(e.in_charge);
      banner.textContent = "EMERGENCY " + e.in_charge + (node && node.feedback ? ": " + node.feedback : "") +
        (e.fired && e.fired.length > 1 ? " (also: " + e.fired.slice(1).join(", ") + ")" : "");
      banner.hidden = false;
    } else {
      banner.hidden = true;
    }
  }

  function drawTree() {
    const box = $("tree");
    const tree = info.tree || {};
    treeNodes = {};
    treeEdges = [];
    if (tree.svg) {
      box.innerHTML = tree.svg;
      const byId = {};
      for (const [name, id] of Object.entries(tree.ids || {})) {
        const g = box.querySelector("#" + CSS.escape(id));
        if (g) { treeNodes[name] = g; byId[id] = name; g.addEventListener("click", () => detail(name)); }
      }
      box.querySelectorAll("g.edge").forEach((g) => {
        const ends = (g.id || "").split("-");
        if (ends.length === 2 && byId[ends[0]] && byId[ends[1]]) treeEdges.push([g, byId[ends[0]], byId[ends[1]]]);
      });
      return;
    }
    // No drawing (no graphviz on the executive's computer): the tree as an outline.
    const note = document.createElement("p");
    note.textContent = tree.note || "no drawing of the tree";
    box.append(note);
    const kids = {};
    const roots = [];
    for (const n of info.nodes || []) {
      if (n.parent == null) roots.push(n); else (kids[n.parent] = kids[n.parent] || []).push(n);
    }
    const list = (nodes) => {
      const ul = document.createElement("ul");
      for (const n of nodes) {
        const li = document.createElement("li");
        const span = document.createElement("span");
        span.textContent = n.name + (n.name !== n.class ? " (" + n.class + ")" : "");
        li.append(span);
        span.addEventListener("click", () => detail(n.name));
        treeNodes[n.name] = li;
        if (kids[n.name]) li.append(list(kids[n.name]));
        ul.append(li);
      }
      return ul;
    };
    box.append(list(roots));
  }

  function detail(name) {
    const n = (doc && doc.tree || []).find((x) => x.name === name);
    $("node-detail").textContent = n ? name + ": " + n.status + (n.feedback ? ": " + n.feedback : "") : name;
  }

  // An emergency condition's FAILURE says it did not fire, not that something failed; so does that of a guard or
  // selector whose every child is such a condition or was not ticked (executive/review/render.py's not_fired).
  function notFired(tree) {
    const kids = {}, byName = {}, quiet = new Set();
    for (const n of tree) { byName[n.name] = n; (kids[n.parent] = kids[n.parent] || []).push(n.name); }
    const visit = (name) => {
      const below = (kids[name] || []).map((k) => [k, visit(k)]);
      const n = byName[name];
      if (!n || n.status !== "FAILURE") return false;
      const quietKids = below.length && below.some(([, q]) => q) &&
        below.every(([k, q]) => q || !byName[k] || byName[k].status === "INVALID");
      if ((n.branch && n.leaf) || quietKids) { quiet.add(name); return true; }
      return false;
    };
    for (const n of tree) if (!n.parent || !byName[n.parent]) visit(n.name);
    return quiet;
  }

  function renderTree() {
    const status = {};
    const inCharge = (doc.emergency || {}).in_charge;
    const emergency = new Set();
    for (const n of doc.tree || []) {
      status[n.name] = n;
      if (inCharge && n.branch === inCharge) { emergency.add(n.name); if (n.parent) emergency.add(n.parent); }
    }
    const quiet = notFired(doc.tree || []);
    for (const [name, el] of Object.entries(treeNodes)) {
      const n = status[name];
      const st = n ? n.status : "INVALID";
      const shown = quiet.has(name) ? "quiet" : st;
      const cls = (el.tagName.toLowerCase() === "li" ? "" : "node ") + "bt-" + shown + (emergency.has(name) ? " bt-emergency" : "");
      if (el.getAttribute("class") !== cls) el.setAttribute("class", cls);
      el.dataset.status = st;
      const title = el.querySelector("title");
      const text = name + ": " + (quiet.has(name) ? "not fired (FAILURE)" : st) + (n && n.feedback ? ": " + n.feedback : "");
      if (title && title.textContent !== text) title.textContent = text;
    }
    for (const [g, a, b] of treeEdges) {
      const running = status[a] && status[b] && status[a].status === "RUNNING" && status[b].status === "RUNNING";
      g.setAttribute("class", running ? "edge running" : "edge");
    }
  }

  // -- the map: Web Mercator, fitted to what there is to show; tiles only where ?tiles= gives them -----------------
  function merc(lat, lon) {
    const s = Math.sin(lat * Math.PI / 180);
    return [(lon + 180) / 360, 0.5 - Math.log((1 + s) / (1 - s)) / (4 * Math.PI)];
  }
  function unmerc(x, y) {
    return [Math.atan(Math.sinh(Math.PI * (1 - 2 * y))) * 180 / Math.PI, x * 360 - 180];
  }
  function metres(lat1, lon1, lat2, lon2) {
    const k = Math.PI / 180;
    const dx = (lon2 - lon1) * k * Math.cos((lat1 + lat2) / 2 * k);
    return 6371000 * Math.hypot(dx, (lat2 - lat1) * k);
  }
  function el(tag, attrs, parent, text) {
    const e = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (text != null) e.textContent = text;
    if (parent) parent.append(e);
    return e;
  }

  function renderMap() {
    const svg = $("map");
    const W = 600, H = 450;
    const t = doc.telemetry || {};
    const fence = info.fence || {};
    const home = t.home_lat_deg != null ? [t.home_lat_deg, t.home_lon_deg] : null;
    const plan = doc.plan;
    const pts = [];
    if (home) pts.push(home);
    if (plan) plan.route.forEach((p) => pts.push(p));
    if (plan) (plan.earlier || []).forEach((q) => pts.push([q.lat, q.lon]));
    track.forEach((p) => pts.push([p[1], p[2]]));
    (fence.rally || []).forEach((r) => pts.push([r[0], r[1]]));
    (fence.shapes || []).forEach((s) => { if (s.kind === "polygon") s.vertices.forEach((v) => pts.push(v)); });
    const here = t.lat_deg != null && (t.lat_deg || t.lon_deg) ? [t.lat_deg, t.lon_deg] : null;
    if (here) pts.push(here);
    svg.textContent = "";
    if (!pts.length) {
      el("text", {x: W / 2, y: H / 2, "text-anchor": "middle"}, svg, "no position yet");
      projection = null;
      return;
    }
    const ws = pts.map((p) => merc(p[0], p[1]));
    let x0 = Math.min(...ws.map((w) => w[0])), x1 = Math.max(...ws.map((w) => w[0]));
    let y0 = Math.min(...ws.map((w) => w[1])), y1 = Math.max(...ws.map((w) => w[1]));
    const lat0 = pts[0][0];
    const worldM = 40075016.7 * Math.cos(lat0 * Math.PI / 180);  // metres per world unit here
    const circles = [];
    if (home && fence.max_distance_m) circles.push({c: home, r: fence.max_distance_m, inclusion: true, cls: "fence"});
    for (const s of fence.shapes || []) {
      if (s.kind !== "circle") continue;
      const c = s.around_home ? home : s.center;
      if (c) circles.push({c: c, r: s.radius_m, inclusion: s.inclusion, cls: s.inclusion ? "fence" : "exclusion"});
    }
    // A circle joins the box only where it is not much larger than the rest: the route matters more than the
    // whole of an 800 m fence (which is then drawn in part).
    const others = Math.max(x1 - x0, y1 - y0, 100 / worldM);
    for (const c of circles) {
      const w = merc(c.c[0], c.c[1]);
      const r = c.r / worldM;
      if (r > others) continue;
      x0 = Math.min(x0, w[0] - r); x1 = Math.max(x1, w[0] + r); y0 = Math.min(y0, w[1] - r); y1 = Math.max(y1, w[1] + r);
    }
    const span = Math.max(x1 - x0, y1 - y0, 60 / worldM);
    const scale = Math.min(W / Math.max(x1 - x0, span * 0.3), H / Math.max(y1 - y0, span * 0.3)) / 1.12;  // px per world unit
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
    const P = (lat, lon) => { const w = merc(lat, lon); return [W / 2 + (w[0] - cx) * scale, H / 2 + (w[1] - cy) * scale]; };
    projection = {scale: scale, cx: cx, cy: cy, W: W, H: H};
    if (TILES) drawTiles(svg, scale, cx, cy, W, H);
    const pxPerM = scale / worldM;
    let beyond = 0;
    for (const c of circles) {
      const [x, y] = P(c.c[0], c.c[1]);
      const r = c.r * pxPerM;
      el("circle", {cx: x, cy: y, r: r, class: c.cls}, svg);
      if (c.inclusion && x - r < 0 && x + r > W && y - r < 0 && y + r > H) {
        el("text", {x: W - 8, y: 16 + 14 * beyond++, "text-anchor": "end", class: "note"}, svg,
          "inclusion circle of " + c.r + " m: beyond this view");
      }
    }
    for (const s of fence.shapes || []) {
      if (s.kind !== "polygon") continue;
      el("polygon", {points: s.vertices.map((v) => P(v[0], v[1]).join(",")).join(" "), class: s.inclusion ? "fence" : "exclusion"}, svg);
    }
    if (plan && plan.route.length) {
      // A changed plan starts where the vehicle was when it changed; the first plan at home.
      const route = home && !(doc.progress || {}).changes ? [home].concat(plan.route) : plan.route;
      el("polyline", {points: route.map((p) => P(p[0], p[1]).join(",")).join(" "), class: "route", id: "route"}, svg);
    }
    if (track.length) {
      el("polyline", {points: track.map((p) => P(p[1], p[2]).join(",")).join(" "), class: "track", id: "track",
        "data-points": track.length}, svg);
    }
    (fence.rally || []).forEach((r, i) => {
      const [x, y] = P(r[0], r[1]);
      const g = el("g", {class: "rally"}, svg);
      el("polygon", {points: [x, y - 9, x - 7, y + 5, x + 7, y + 5].join(" ")}, g);
      el("title", {}, g, "rally point " + (i + 1));
    });
    const prog = doc.progress || {};
    const reached = new Set(prog.reached || []);
    const added = new Set(prog.added || []);
    if (plan) {
      const earlier = (plan.earlier || []).filter((q) => reached.has(q.n));  // flown under an earlier plan
      for (const poi of earlier.concat(plan.pois)) {
        const [x, y] = P(poi.lat, poi.lon);
        const cls = "poi" + (reached.has(poi.n) ? " reached" : "") + (prog.next === poi.n ? " next" : "") + (added.has(poi.n) ? " added" : "");
        const g = el("g", {class: cls, "data-poi": poi.n}, svg);
        el("circle", {cx: x, cy: y, r: 9}, g);
        el("text", {x: x, y: y}, g, String(poi.n));
      }
    }
    if (home) {
      const [x, y] = P(home[0], home[1]);
      const g = el("g", {class: "home"}, svg);
      el("rect", {x: x - 8, y: y - 8, width: 16, height: 16}, g);
      el("text", {x: x, y: y}, g, "H");
    }
    if (here) {
      const [x, y] = P(here[0], here[1]);
      el("circle", {cx: x, cy: y, r: 7, class: "vehicle", id: "vehicle-mark"}, svg);
    }
    // the scale bar: 1, 2 or 5 times a power of ten, near 120 px
    const target = 120 / pxPerM;
    const pow = Math.pow(10, Math.floor(Math.log10(target)));
    const len = [5, 2, 1].map((k) => k * pow).find((v) => v <= target) || pow;
    const g = el("g", {class: "scale"}, svg);
    el("line", {x1: 12, y1: H - 14, x2: 12 + len * pxPerM, y2: H - 14}, g);
    el("text", {x: 12, y: H - 20}, g, len >= 1000 ? len / 1000 + " km" : len + " m");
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

  function renderTimeline() {  // the newest first
    const list = $("timeline");
    const start = info.started;
    if (timelineShown > events.length) { list.textContent = ""; timelineShown = 0; }
    for (const e of events.slice(timelineShown)) {
      const li = document.createElement("li");
      const kind = e.kind || e.logger || "log";
      li.className = "k-" + kind;
      const t = e.t != null ? e.t : (start ? e.time - start : 0);
      li.textContent = "+" + t.toFixed(1).padStart(6) + " s  " + (e.message.startsWith(kind) ? "" : kind + ": ") + e.message;
      list.prepend(li);
    }
    while (list.children.length > 400) list.lastChild.remove();
    timelineShown = events.length;
  }

  // -- commands: each confirmed here, answered by the tree (accepted or refused, with the reason) --------------
  function setupControls() {
    document.querySelectorAll("#controls button").forEach((b) => {
      b.onclick = () => {
        const a = b.dataset.action;
        if (a === "add-poi") { addingPoi = !addingPoi; b.classList.toggle("on", addingPoi); $("map").classList.toggle("adding", addingPoi); return; }
        const what = {pause: ["Pause the mission (the vehicle holds where it is)?", "/pause", {}],
          resume: ["Resume the mission?", "/resume", {}],
          "abort-rtl": ["Abort the mission and return to launch?", "/abort", {action: "rtl"}],
          "abort-land": ["Abort the mission and land where it is?", "/abort", {action: "land"}]}[a];
        ask(what[0], () => send(what[1], what[2]));
      };
    });
    $("confirm-yes").onclick = () => { const f = confirmAction; closeConfirm(); if (f) f(); };
    $("confirm-no").onclick = closeConfirm;
    $("map").addEventListener("click", (ev) => {
      if (!addingPoi || !projection) return;
      const svg = $("map");
      const pt = svg.createSVGPoint();
      pt.x = ev.clientX; pt.y = ev.clientY;
      const local = pt.matrixTransform(svg.getScreenCTM().inverse());
      const p = projection;
      const [lat, lon] = unmerc(p.cx + (local.x - p.W / 2) / p.scale, p.cy + (local.y - p.H / 2) / p.scale);
      const alt = (info.parameters || {}).altitude_m;
      ask("Add a PoI at " + lat.toFixed(6) + ", " + lon.toFixed(6) + (alt ? " (" + alt + " m)" : "") + "?",
        () => send("/pois", {lat: +lat.toFixed(7), lon: +lon.toFixed(7)}));
    });
  }
  function ask(text, action) {
    $("confirm-text").textContent = text;
    confirmAction = action;
    $("confirm").hidden = false;
  }
  function closeConfirm() { $("confirm").hidden = true; confirmAction = null; }
  async function send(path, body) {
    const box = $("answer");
    box.hidden = false;
    box.className = "pending";
    box.textContent = "sent: waiting for the tree's answer";
    let r;
    try { r = await post(API + path, body); } catch (e) { box.className = "refused"; box.textContent = "not sent: " + e; return; }
    const a = r.answer || {};
    const verdict = a.verdict || (r.status === 200 ? "accepted" : "refused");
    box.className = verdict;
    box.textContent = (a.kind ? a.kind + " " : "") + verdict + ": " + (a.reason || a.error || "HTTP " + r.status);
  }

  window.addEventListener("hashchange", () => {  // a link with #token= to the page already open
    if (/token=/.test(location.hash)) { readToken(); location.reload(); }
  });
  boot();
})();
