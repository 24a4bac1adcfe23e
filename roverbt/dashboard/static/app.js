// roverbt dashboard: one websocket brings JSON messages (hello, map, update, stopped, ended) and, after each
// update that has one, the camera frame as a binary JPEG. Plain JS, no libraries.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const MAX_PATH_POINTS = 4000;
const $ = (id) => document.getElementById(id);

const state = {
  token: null,
  ws: null,
  pendingFrameSeq: null,
  frameUrl: null,
  frames: 0,
  path: [],
  bounds: null,      // [x0, y0, x1, y1] of the map's view, metres
  fixedBounds: false, // the world's mat: the view does not follow the path
  treeShape: "",
  bbRows: new Map(),
  stopped: false,
  ended: false,
};

function authHeaders() {
  return state.token ? { "X-Dashboard-Token": state.token } : {};
}

function setConnection(text, kind) {
  const el = $("connection");
  el.textContent = text;
  el.dataset.state = kind;
}

// ----- token ------------------------------------------------------------------------------------------------

function tokenFromHash() {
  const match = /(?:^|[#&])token=([^&]*)/.exec(location.hash);
  if (!match) return null;
  history.replaceState(null, "", location.pathname + location.search); // keep the token out of the address bar
  return decodeURIComponent(match[1]);
}

function askToken(message) {
  $("login").hidden = false;
  $("login-error").textContent = message || "";
  $("token").focus();
}

async function tokenAccepted() {
  const response = await fetch("/state", { headers: authHeaders(), cache: "no-store" });
  return response.status !== 401;
}

async function start() {
  let info = { token_required: false, title: "roverbt" };
  try {
    const response = await fetch("/api/info", { cache: "no-store" });
    info = await response.json();
  } catch (err) {
    setConnection("server unreachable", "failed");
    setTimeout(start, 2000);
    return;
  }
  document.title = `${info.title} dashboard`;
  $("title").textContent = info.title;
  if (info.token_required) {
    state.token = tokenFromHash() || sessionStorage.getItem("roverbt-token");
    if (!state.token || !(await tokenAccepted())) {
      askToken(state.token ? "That token was refused." : "");
      return;
    }
    sessionStorage.setItem("roverbt-token", state.token);
  }
  connect();
}

$("login-form").addEventListener("submit", async (event) => {
  event.preventDefault();
  state.token = $("token").value;
  if (await tokenAccepted()) {
    sessionStorage.setItem("roverbt-token", state.token);
    $("login").hidden = true;
    connect();
  } else {
    askToken("That token was refused.");
  }
});

// ----- websocket --------------------------------------------------------------------------------------------

function connect() {
  const scheme = location.protocol === "https:" ? "wss:" : "ws:";
  const query = state.token ? `?token=${encodeURIComponent(state.token)}` : "";
  const ws = new WebSocket(`${scheme}//${location.host}/ws${query}`);
  ws.binaryType = "blob";
  state.ws = ws;
  setConnection("connecting", "connecting");
  ws.onopen = () => setConnection("live", "open");
  ws.onmessage = (event) => {
    if (typeof event.data === "string") {
      handle(JSON.parse(event.data));
    } else {
      showFrame(event.data);
    }
  };
  ws.onclose = () => {
    state.ws = null;
    setConnection(state.ended ? "run over" : "disconnected: retrying", "closed");
    if (!state.ended) setTimeout(connect, 1000);
  };
}

function handle(msg) {
  switch (msg.type) {
    case "hello":
      state.path = msg.path || [];
      drawPath();
      if (msg.stopped) markStopped("dashboard: stop pressed");
      break;
    case "map":
      drawMap(msg.map);
      break;
    case "update":
      showUpdate(msg);
      break;
    case "stopped":
      markStopped(msg.reason);
      break;
    case "ended":
      state.ended = true;
      $("run-state").textContent = msg.text;
      $("stop").disabled = true;
      break;
    default:
      break;
  }
}

function showFrame(blob) {
  const img = $("camera");
  const url = URL.createObjectURL(blob);
  const old = state.frameUrl;
  state.frameUrl = url;
  img.onload = () => { if (old) URL.revokeObjectURL(old); };
  img.src = url;
  state.frames += 1;
  img.dataset.frame = String(state.pendingFrameSeq ?? state.frames);
  $("frame-info").textContent = `frame ${img.dataset.frame} (${Math.round(blob.size / 1024)} KiB)`;
}

function showUpdate(msg) {
  state.pendingFrameSeq = msg.frame_seq;
  $("clock").textContent = `tick ${msg.tick}  t ${Number(msg.t).toFixed(2)} s`;
  $("tip").textContent = msg.tip ? `running: ${msg.tip}` : "";
  if (msg.tree) {
    showTree(msg.tree);
  } else if (msg.statuses) {
    showStatuses(msg.statuses);
  }
  showCommand(msg.command);
  showBlackboard(msg.blackboard || {});
  if (msg.pose) {
    addPose(msg.pose);
    $("pose-source").textContent = msg.pose_source === "truth" ? "(simulator: true pose)" : "(wheel odometry)";
  }
}

// ----- the tree ---------------------------------------------------------------------------------------------

function shapeOf(node) {
  return `${node.name}|${node.kind}(${(node.children || []).map(shapeOf).join(",")})`;
}

function nodeElement(node) {
  const li = document.createElement("li");
  li.className = "node";
  const row = document.createElement("div");
  row.className = "row";
  for (const cls of ["status", "name", "kind", "feedback"]) {
    const span = document.createElement("span");
    span.className = cls;
    row.appendChild(span);
  }
  li.appendChild(row);
  const kids = node.children || [];
  if (kids.length) {
    const ul = document.createElement("ul");
    for (const child of kids) ul.appendChild(nodeElement(child));
    li.appendChild(ul);
  }
  return li;
}

function fillNode(li, node) {
  li.dataset.status = node.status;
  li.dataset.name = node.name;
  const [status, name, kind, feedback] = li.firstChild.children;
  status.textContent = node.status;
  name.textContent = node.name;
  kind.textContent = node.kind || "";
  feedback.textContent = node.feedback || "";
  const kids = node.children || [];
  if (kids.length) {
    const items = li.lastChild.children;
    kids.forEach((child, i) => fillNode(items[i], child));
  }
}

function showTree(tree) {
  const root = $("tree");
  const shape = shapeOf(tree);
  if (shape !== state.treeShape) { // a new tree: build its elements once, then only their contents change
    root.replaceChildren(nodeElement(tree));
    state.treeShape = shape;
  }
  fillNode(root.firstChild, tree);
}

function showStatuses(statuses) {
  // A replayed record without the tree's shape: the statuses by name, as a flat list.
  const tree = { name: "statuses", kind: "", status: "INVALID", feedback: "",
    children: Object.entries(statuses).map(([name, status]) => ({ name, kind: "", status, feedback: "", children: [] })) };
  showTree(tree);
}

// ----- command and blackboard -------------------------------------------------------------------------------

function showCommand(command) {
  const [vx, vy, wz] = command || [null, null, null];
  $("cmd-vx").textContent = vx === null ? "-" : vx.toFixed(3);
  $("cmd-vy").textContent = vy === null ? "-" : vy.toFixed(3);
  $("cmd-wz").textContent = wz === null ? "-" : wz.toFixed(3);
}

function shortText(value) {
  const text = typeof value === "string" ? value : JSON.stringify(value);
  return text && text.length > 240 ? `${text.slice(0, 237)}...` : text;
}

function showBlackboard(entries) {
  const body = $("blackboard").tBodies[0];
  const keys = Object.keys(entries).sort();
  const stamps = keys.map((k) => (entries[k] || {}).stamp).filter((s) => typeof s === "number");
  const newest = stamps.length ? Math.max(...stamps) : null;
  for (const [key, row] of state.bbRows) {
    if (!(key in entries)) { row.remove(); state.bbRows.delete(key); }
  }
  for (const key of keys) {
    let row = state.bbRows.get(key);
    if (!row) {
      row = body.insertRow();
      for (let i = 0; i < 3; i += 1) row.insertCell();
      row.cells[0].textContent = key;
      row.dataset.key = key;
      state.bbRows.set(key, row);
      // keep the rows in key order
      const after = [...state.bbRows.keys()].sort().find((k) => k > key);
      if (after) body.insertBefore(row, state.bbRows.get(after));
    }
    const entry = entries[key] || {};
    // Age against the newest entry: the run's clock is not the page's (a stale value stands out).
    row.cells[1].textContent = typeof entry.stamp === "number" && newest !== null ? (newest - entry.stamp).toFixed(2) : "";
    row.cells[2].textContent = shortText(entry.value);
  }
}

// ----- the map ----------------------------------------------------------------------------------------------

function svg(tag, attrs) {
  const el = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
  return el;
}

function pointsText(points) {
  return points.map((p) => `${p[0]},${p[1]}`).join(" ");
}

function setView(bounds) {
  const [x0, y0, x1, y1] = bounds;
  const pad = 0.1;
  state.bounds = bounds;
  $("map").setAttribute("viewBox", `${x0 - pad} ${-y1 - pad} ${x1 - x0 + 2 * pad} ${y1 - y0 + 2 * pad}`);
}

function drawMap(map) {
  const world = $("map-world");
  const labels = $("map-labels");
  world.replaceChildren();
  labels.replaceChildren();
  const addLine = (line) => {
    const tag = line.closed ? "polygon" : "polyline";
    const attrs = { points: pointsText(line.points), fill: "none", stroke: line.colour, "stroke-width": line.width,
      "stroke-linejoin": "round" };
    if (line.dash) attrs["stroke-dasharray"] = line.dash.join(" ");
    world.appendChild(svg(tag, attrs));
  };
  (map.roads || []).forEach(addLine);
  (map.lines || []).forEach(addLine);
  for (const slot of map.slots || []) {
    world.appendChild(svg("polygon", { points: pointsText(slot.corners), class: "map-slot" }));
  }
  const propColour = { sign: "#1e88e5", traffic_light: "#fdd835" };
  for (const prop of map.props || []) {
    world.appendChild(svg("circle", { cx: prop.x, cy: prop.y, r: 0.035, class: "map-prop",
      fill: propColour[prop.kind] || "#bdbdbd" }));
    const text = svg("text", { x: prop.x + 0.05, y: -prop.y, class: "map-label" });
    text.textContent = prop.label;
    labels.appendChild(text);
  }
  state.fixedBounds = true;
  setView(map.bounds);
}

function addPose(pose) {
  const [x, y, yaw] = pose;
  const car = $("car");
  car.setAttribute("transform", `translate(${x},${y}) rotate(${(yaw * 180) / Math.PI})`);
  car.setAttribute("visibility", "visible");
  $("pose").textContent = `x ${x.toFixed(3)} m  y ${y.toFixed(3)} m  yaw ${((yaw * 180) / Math.PI).toFixed(1)} deg`;
  const last = state.path[state.path.length - 1];
  if (!last || Math.hypot(x - last[0], y - last[1]) >= 0.01) {
    state.path.push([x, y]);
    if (state.path.length > MAX_PATH_POINTS) state.path = state.path.filter((_, i) => i % 2 === 0);
    drawPath();
  }
}

function drawPath() {
  $("path").setAttribute("points", pointsText(state.path));
  if (state.fixedBounds || !state.path.length) return;
  // No world (a robot): the view follows the odometry path, with room around it.
  const xs = state.path.map((p) => p[0]);
  const ys = state.path.map((p) => p[1]);
  const b = [Math.min(...xs) - 0.5, Math.min(...ys) - 0.5, Math.max(...xs) + 0.5, Math.max(...ys) + 0.5];
  const cur = state.bounds;
  if (!cur || b[0] < cur[0] || b[1] < cur[1] || b[2] > cur[2] || b[3] > cur[3]) {
    setView([Math.min(b[0], cur ? cur[0] : b[0]), Math.min(b[1], cur ? cur[1] : b[1]),
      Math.max(b[2], cur ? cur[2] : b[2]), Math.max(b[3], cur ? cur[3] : b[3])]);
  }
}

// ----- STOP -------------------------------------------------------------------------------------------------

function markStopped(reason) {
  state.stopped = true;
  $("stop").disabled = true;
  $("stop").textContent = "STOPPED";
  $("run-state").textContent = reason || "stopped";
}

async function pressStop() {
  if (state.stopped) return;
  try {
    const response = await fetch("/stop", { method: "POST", headers: authHeaders(), cache: "no-store" });
    if (response.ok) {
      markStopped("dashboard: stop pressed");
    } else {
      $("run-state").textContent = `stop refused (${response.status})`;
    }
  } catch (err) {
    $("run-state").textContent = "stop could not reach the run: press Ctrl-C where it runs";
  }
}

$("stop").addEventListener("click", pressStop);
document.addEventListener("keydown", (event) => {
  if (event.key === "Escape") pressStop();
});

start();
