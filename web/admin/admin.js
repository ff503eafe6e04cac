// The camnav admin page: camera health (live), a camera's latest frame on request, building
// uploads with every validation problem listed, versions with rollback, active sessions. Admin
// routes need the bearer token; it is kept for this tab only (sessionStorage).
const TOKEN_KEY = "camnav.admin-token";
const REFRESH_MS = 2000;
const $ = (id) => document.getElementById(id);

let token = sessionStorage.getItem(TOKEN_KEY) || "";

/** fetch() with the token; resolves {status, body} with a parsed JSON body when there is one. */
async function api(method, path, body, { raw = false } = {}) {
  const headers = {};
  if (token) headers.Authorization = "Bearer " + token;
  if (body !== undefined && typeof body === "string") headers["Content-Type"] = "application/json";
  const res = await fetch(path, { method, headers, body });
  if (raw) return { status: res.status, blob: res.ok ? await res.blob() : null, body: res.ok ? null : await res.json().catch(() => null) };
  const text = await res.text();
  let parsed = null;
  try {
    parsed = text ? JSON.parse(text) : null;
  } catch {
    parsed = null;
  }
  return { status: res.status, body: parsed };
}

const errorText = (r) => (r.body && r.body.error ? r.body.error.message : "the server answered " + r.status);

function cell(text, className) {
  const td = document.createElement("td");
  td.textContent = text;
  if (className) td.className = className;
  return td;
}

function age(s) {
  if (s == null) return "never";
  if (s < 60) return s.toFixed(1) + " s ago";
  return Math.round(s / 60) + " min ago";
}

// --- sign in ---
function setSignedIn(ok) {
  $("who").textContent = ok ? "Signed in" : "Signed out";
  $("who").dataset.state = ok ? "tracking" : "idle";
  $("signout").hidden = !ok;
  for (const s of document.querySelectorAll(".needs-admin")) s.setAttribute("aria-disabled", String(!ok));
  for (const c of document.querySelectorAll(".needs-admin button, .needs-admin input")) c.disabled = !ok;
  for (const b of document.querySelectorAll("#cameras button")) b.disabled = !ok;
}

async function signIn(candidate) {
  token = candidate;
  const r = await api("GET", "/api/v1/building/versions");
  if (r.status === 200) {
    sessionStorage.setItem(TOKEN_KEY, token);
    $("signin-problem").textContent = "";
    setSignedIn(true);
    showVersions(r.body.versions);
    return true;
  }
  token = "";
  sessionStorage.removeItem(TOKEN_KEY);
  setSignedIn(false);
  $("signin-problem").textContent = "Not signed in: " + errorText(r) + ".";
  return false;
}

$("signin-form").addEventListener("submit", (ev) => {
  ev.preventDefault();
  signIn($("token").value.trim());
});
$("signout").addEventListener("click", () => {
  token = "";
  sessionStorage.removeItem(TOKEN_KEY);
  $("token").value = "";
  $("versions").tBodies[0].replaceChildren();
  setSignedIn(false);
});

// --- cameras ---
async function refreshCameras() {
  const r = await api("GET", "/api/v1/cameras");
  if (r.status !== 200) {
    $("cameras-summary").textContent = "Camera health is not available: " + errorText(r) + ".";
    return;
  }
  const cams = r.body.cameras;
  const online = cams.filter((c) => c.health === "online").length;
  $("cameras-summary").textContent = online + " of " + cams.length + " cameras online.";
  $("cameras").tBodies[0].replaceChildren(
    ...cams.map((c) => {
      const tr = document.createElement("tr");
      tr.dataset.camera = c.id;
      tr.append(
        cell(c.name ? c.name + " (" + c.id + ")" : c.id),
        cell(c.floor),
        cell(c.health, "health-" + c.health),
        cell(c.fps.toFixed(1) + " / " + c.configured_fps),
        cell(age(c.last_frame_age_s)),
        cell(String(c.reconnects)),
        cell(c.last_error || ""),
      );
      const td = document.createElement("td");
      const b = document.createElement("button");
      b.type = "button";
      b.textContent = "Show";
      b.setAttribute("aria-label", "Show the latest frame of " + (c.name || c.id));
      b.disabled = !token;
      b.addEventListener("click", () => showSnapshot(c));
      td.appendChild(b);
      tr.appendChild(td);
      return tr;
    }),
  );
}

async function showSnapshot(c) {
  const r = await api("GET", "/api/v1/cameras/" + encodeURIComponent(c.id) + "/snapshot", undefined, { raw: true });
  const fig = $("snapshot");
  fig.hidden = false;
  const img = $("snapshot-img");
  if (img.src) URL.revokeObjectURL(img.src);
  if (r.status !== 200) {
    img.removeAttribute("src");
    img.hidden = true;
    $("snapshot-caption").textContent = "No frame of " + (c.name || c.id) + ": " + errorText(r) + ".";
    return;
  }
  img.hidden = false;
  img.src = URL.createObjectURL(r.blob);
  img.alt = "Latest frame of " + (c.name || c.id);
  $("snapshot-caption").textContent = (c.name || c.id) + ", " + new Date().toLocaleTimeString() + " (not stored).";
}

// --- building upload ---
$("upload-form").addEventListener("submit", async (ev) => {
  ev.preventDefault();
  const file = $("building-file").files[0];
  const result = $("upload-result");
  const list = $("problems");
  list.replaceChildren();
  if (!file) return;
  result.textContent = "Checking " + file.name + "…";
  const r = await api("PUT", "/api/v1/building", await file.text());
  if (r.status === 200) {
    result.textContent = "Version " + r.body.version + " of " + r.body.building + " is now served.";
    refreshVersions();
    return;
  }
  const problems = (r.body && r.body.error && r.body.error.problems) || [];
  result.textContent = problems.length
    ? file.name + " was not stored: " + problems.length + " problem" + (problems.length > 1 ? "s" : "") + "."
    : file.name + " was not stored: " + errorText(r) + ".";
  list.replaceChildren(
    ...problems.map((p) => {
      const li = document.createElement("li");
      const code = document.createElement("code");
      code.textContent = p.path || "(the file)";
      li.append(code, document.createTextNode(": " + p.message));
      return li;
    }),
  );
});

// --- versions ---
function showVersions(versions) {
  $("versions-status").textContent = versions.length + " stored version" + (versions.length === 1 ? "" : "s") + ".";
  $("versions").tBodies[0].replaceChildren(
    ...versions
      .slice()
      .reverse()
      .map((v) => {
        const tr = document.createElement("tr");
        tr.append(
          cell(String(v.version)),
          cell(v.building),
          cell(new Date(v.created_unix * 1000).toLocaleString()),
          cell(Math.round(v.size_bytes / 1024) + " KiB"),
          cell(v.sha256.slice(0, 12)),
        );
        const td = document.createElement("td");
        if (v.active) {
          td.textContent = "served";
        } else {
          const b = document.createElement("button");
          b.type = "button";
          b.textContent = "Roll back to " + v.version;
          b.addEventListener("click", () => rollback(v.version));
          td.appendChild(b);
        }
        tr.appendChild(td);
        return tr;
      }),
  );
}

async function refreshVersions() {
  const r = await api("GET", "/api/v1/building/versions");
  if (r.status === 200) showVersions(r.body.versions);
  else $("versions-status").textContent = "Versions are not available: " + errorText(r) + ".";
}

async function rollback(version) {
  const r = await api("POST", "/api/v1/building/rollback", JSON.stringify({ version }));
  if (r.status === 200) await refreshVersions();
  $("versions-status").textContent = r.status === 200 ? "Version " + version + " is served again." : "Rollback failed: " + errorText(r) + ".";
}

// --- sessions ---
async function refreshSessions() {
  const r = await api("GET", "/api/v1/sessions");
  if (r.status !== 200) return;
  const sessions = r.body.sessions;
  $("sessions-summary").textContent = sessions.length + " active session" + (sessions.length === 1 ? "" : "s") + ".";
  $("sessions").tBodies[0].replaceChildren(
    ...sessions.map((s) => {
      const tr = document.createElement("tr");
      tr.append(
        cell(s.id),
        cell(s.state),
        cell(s.area || ""),
        cell(s.destination || ""),
        cell(String(s.frames)),
        cell(String(s.dropped)),
        cell(Math.round(s.age_s) + " s"),
      );
      return tr;
    }),
  );
}

// --- semantic map ---
const PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#ff7f0e"];
let building = null;

function areaColor(areaId) {
  if (!areaId) return "#000000";
  const i = building.areas.findIndex((a) => a.id === areaId);
  return PALETTE[(i < 0 ? 0 : i) % PALETTE.length];
}

async function refreshSemanticMap() {
  const floor = $("semantic-floor").value;
  const r = await api("GET", "/api/v1/semantic-map?floor=" + encodeURIComponent(floor));
  if (r.status !== 200) {
    $("semantic-summary").textContent = "The semantic map is not available: " + errorText(r) + ".";
    return;
  }
  const map = r.body;
  const f = map.floors.find((x) => x.floor === floor) || { points: 0, areas: [] };
  $("semantic-summary").textContent =
    f.points + " points on this floor" + (map.truncated ? " (the first " + map.points.length + " drawn)" : "") + ".";
  $("semantic-counts").tBodies[0].replaceChildren(
    ...f.areas.map((a) => {
      const tr = document.createElement("tr");
      const name = document.createElement("td");
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = areaColor(a.area);
      name.append(swatch, document.createTextNode(a.name || "(outside every area)"));
      tr.append(name, cell(String(a.points)));
      return tr;
    }),
  );
  // The plan: areas outlined, points from above.
  const canvas = $("semantic-plan");
  const ctx = canvas.getContext("2d");
  const areas = building.areas.filter((a) => a.floor === floor);
  const xs = areas.flatMap((a) => a.polygon.map((p) => p[0]));
  const ys = areas.flatMap((a) => a.polygon.map((p) => p[1]));
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  if (!xs.length) return;
  const x0 = Math.min(...xs) - 1, x1 = Math.max(...xs) + 1, y0 = Math.min(...ys) - 1, y1 = Math.max(...ys) + 1;
  const s = Math.min(canvas.width / (x1 - x0), canvas.height / (y1 - y0));
  const px = (p) => [(p[0] - x0) * s, canvas.height - (p[1] - y0) * s];
  ctx.lineWidth = 1;
  for (const a of areas) {
    ctx.beginPath();
    a.polygon.map(px).forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
    ctx.closePath();
    ctx.strokeStyle = "#4a5360";
    ctx.stroke();
    const [cx, cy] = px([a.polygon.reduce((t, p) => t + p[0], 0) / a.polygon.length, a.polygon.reduce((t, p) => t + p[1], 0) / a.polygon.length]);
    ctx.fillStyle = "#4a5360";
    ctx.font = "13px system-ui, sans-serif";
    ctx.fillText(a.name, cx - ctx.measureText(a.name).width / 2, cy);
  }
  for (const p of map.points) {
    const [x, y] = px(p.position);
    ctx.fillStyle = areaColor(p.area);
    ctx.fillRect(x - 1.5, y - 1.5, 3, 3);
  }
  canvas.setAttribute("aria-label", "Semantic map of floor " + floor + ": " + f.points + " points in " + f.areas.length + " areas");
}

async function init() {
  const b = await api("GET", "/api/v1/building");
  if (b.status === 200) {
    building = b.body;
    $("title").textContent = b.body.name + " · camnav admin";
    document.title = b.body.name + " · camnav admin";
    $("semantic-floor").replaceChildren(
      ...building.floors.map((f) => {
        const o = document.createElement("option");
        o.value = f.id;
        o.textContent = f.name;
        return o;
      }),
    );
    $("semantic-floor").addEventListener("change", refreshSemanticMap);
    $("semantic-refresh").addEventListener("click", refreshSemanticMap);
    refreshSemanticMap();
  }
  setSignedIn(false);
  if (token) await signIn(token);
  const tick = () => Promise.all([refreshCameras(), refreshSessions()]).catch(() => {});
  await tick();
  setInterval(tick, REFRESH_MS);
}

init();
