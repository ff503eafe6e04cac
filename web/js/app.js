// The camnav phone client: pick a destination, start, and follow the instructions. Frames go to
// camnavd over the WebSocket one at a time: the next is sent only when the update for the last
// one is back (or after a timeout), so the phone never sends faster than the server answers.
import { Floorplan } from "./floorplan.js";
import { NavSocket, sessionUrl } from "./protocol.js";
import {
  CameraSource,
  DemoSource,
  clearProfile,
  defaultIntrinsics,
  intrinsicsFor,
  intrinsicsProblem,
  loadProfile,
  saveProfile,
} from "./sources.js";

const MAX_PHOTOS = 15; // the server's limit on one calibration form
const MAX_FPS = 10;            // never more frames per second than this
const UPDATE_TIMEOUT_MS = 3000; // a frame without an update by then no longer blocks the next
const SEARCH_DELAY_MS = 150;

const $ = (id) => document.getElementById(id);
const ARROW_DEG = { straight: 0, "slight-right": 45, right: 90, back: 180, left: -90, "slight-left": -45, stairs: 0, elevator: 0 };
const STATE_TEXT = { idle: "Not started", connecting: "Connecting", locating: "Locating", tracking: "Tracking", lost: "Lost", arrived: "Arrived" };
const HINTS = {
  locating: "Point the camera at a sign or a shop front.",
  lost: "Point the camera at a sign.",
};

/** Spoken instructions, started by the user's tap (browsers allow speech only after one). */
class Speaker {
  constructor(button) {
    this.button = button;
    this.muted = false;
    this.available = "speechSynthesis" in window;
    button.addEventListener("click", () => this.setMuted(!this.muted));
  }

  setMuted(muted) {
    this.muted = muted;
    this.button.setAttribute("aria-pressed", String(muted));
    this.button.textContent = muted ? "Voice off" : "Voice on";
    if (muted && this.available) speechSynthesis.cancel();
  }

  unlock() {
    if (this.available) speechSynthesis.speak(new SpeechSynthesisUtterance(""));
  }

  say(text) {
    if (this.muted || !this.available || !text) return;
    speechSynthesis.cancel();
    const u = new SpeechSynthesisUtterance(text);
    u.lang = document.documentElement.lang || "en";
    speechSynthesis.speak(u);
  }
}

class App {
  constructor() {
    this.speaker = new Speaker($("mute"));
    this.destination = null;
    this.session = null;
    this.source = null;
    this.walks = [];
  }

  async init() {
    try {
      const res = await fetch("/api/v1/building");
      if (!res.ok) throw new Error("the server answered " + res.status);
      this.building = await res.json();
    } catch (err) {
      this.hint("Could not load the building: " + err.message);
      return;
    }
    $("title").textContent = this.building.name;
    document.title = this.building.name + " · camnav";
    this.plan = new Floorplan($("plan"), this.building);
    this.plan.loadImages();
    this.bindSearch();
    this.bindSettings();
    this.bindCalibration();
    $("start").addEventListener("click", () => this.start(null));
    $("stop").addEventListener("click", () => this.stop("Navigation stopped."));
    $("demo").addEventListener("click", () => this.startDemo());
    this.loadDemoWalks();
    this.setState("idle");
  }

  // --- destination search ---
  bindSearch() {
    const input = $("search");
    let timer = null;
    input.addEventListener("input", () => {
      clearTimeout(timer);
      timer = setTimeout(() => this.search(input.value.trim()), SEARCH_DELAY_MS);
    });
    $("search-form").addEventListener("submit", (ev) => {
      ev.preventDefault();
      const first = $("results").querySelector("button");
      if (first) first.click();
    });
  }

  async search(q) {
    const list = $("results");
    if (!q) {
      list.replaceChildren();
      return;
    }
    let found = [];
    try {
      const res = await fetch("/api/v1/destinations?q=" + encodeURIComponent(q));
      if (res.ok) found = (await res.json()).destinations;
    } catch {
      found = [];
    }
    if ($("search").value.trim() !== q) return; // a newer search is on its way
    list.replaceChildren(
      ...found.slice(0, 8).map((d) => {
        const li = document.createElement("li");
        const b = document.createElement("button");
        b.type = "button";
        b.textContent = d.name + " ";
        const small = document.createElement("small");
        small.textContent = d.area_name && d.area_name !== d.name ? d.area_name : d.kind;
        b.appendChild(small);
        b.addEventListener("click", () => this.choose(d));
        li.appendChild(b);
        return li;
      }),
    );
    if (found.length === 0) {
      const li = document.createElement("li");
      li.textContent = "No place called “" + q + "”.";
      list.appendChild(li);
    }
  }

  choose(d) {
    this.destination = d;
    $("results").replaceChildren();
    $("search").value = d.name;
    $("chosen").textContent = "Destination: " + d.name + (d.area_name && d.area_name !== d.name ? " (" + d.area_name + ")" : "");
    $("start").disabled = !!this.session;
    if (this.session) this.session.setDestination(d.id);
    this.plan.show(this.plan.state, d);
  }

  // --- camera settings (intrinsics profile) ---
  bindSettings() {
    const fields = ["width", "height", "fx", "fy", "cx", "cy"];
    const fill = (k) => fields.forEach((f) => ($("k-" + f).value = Math.round(k[f] * 100) / 100));
    const describe = () => {
      const p = loadProfile();
      $("profile-status").textContent = p
        ? "Using this phone's saved camera profile (" + p.width + "×" + p.height + ")."
        : "Using a typical phone camera (65° wide). Enter your camera's values for better positions.";
      return p;
    };
    $("settings").addEventListener("toggle", () => {
      const size = this.source ? this.source.size : { width: 640, height: 480 };
      fill(describe() || defaultIntrinsics(size.width, size.height));
      $("k-problem").textContent = "";
    });
    $("k-save").addEventListener("click", () => {
      const k = {};
      fields.forEach((f) => (k[f] = Number($("k-" + f).value)));
      // The calibration's distortion goes with its values (typed ones have none).
      const c = this.calibrated;
      k.distortion = c && fields.every((f) => Math.abs(c[f] - k[f]) < 0.01) ? c.distortion : [0, 0, 0, 0, 0];
      const problem = intrinsicsProblem(k);
      $("k-problem").textContent = problem ? "Not saved: " + problem + "." : "";
      if (problem) return;
      saveProfile(k);
      describe();
      if (this.session) this.hint("Saved; it applies from the next start.");
    });
    $("k-reset").addEventListener("click", () => {
      clearProfile();
      const size = this.source ? this.source.size : { width: 640, height: 480 };
      fill(defaultIntrinsics(size.width, size.height));
      describe();
    });
  }

  // --- chessboard calibration: photos from the camera, fitted by the server ---
  bindCalibration() {
    const photos = [];
    let camera = null;
    const status = (text) => ($("cb-status").textContent = text);
    const counted = () => {
      $("cb-run").disabled = photos.length < 3;
      status(photos.length + " photo" + (photos.length === 1 ? "" : "s") + " taken" + (photos.length < 8 ? " (take 8 or more)." : "."));
    };
    $("cb-camera").addEventListener("click", async () => {
      if (camera || this.session) return;
      try {
        camera = new CameraSource($("preview"));
        await camera.start();
        $("preview").hidden = false;
        $("cb-shoot").disabled = false;
        status("Point the camera at the chessboard.");
      } catch (err) {
        camera = null;
        status("Could not open the camera: " + (err.message || err.name) + ".");
      }
    });
    $("cb-shoot").addEventListener("click", async () => {
      if (!camera || photos.length >= MAX_PHOTOS) return;
      const frame = await camera.grab();
      if (!frame) return;
      photos.push(frame.jpeg);
      counted();
    });
    $("cb-run").addEventListener("click", async () => {
      const form = new FormData();
      form.append("pattern", JSON.stringify({ columns: Number($("cb-columns").value), rows: Number($("cb-rows").value), square_mm: Number($("cb-square").value) }));
      photos.forEach((p, i) => form.append("image", new Blob([p], { type: "image/jpeg" }), "photo" + (i + 1) + ".jpg"));
      status("Calibrating…");
      let r;
      try {
        const res = await fetch("/api/v1/calibrate", { method: "POST", body: form });
        r = await res.json();
      } catch (err) {
        status("Could not calibrate: " + err.message + ".");
        return;
      }
      if (!r.ok) {
        status("Not calibrated: " + r.error.message + ".");
        return;
      }
      for (const f of ["width", "height", "fx", "fy", "cx", "cy"]) $("k-" + f).value = Math.round(r.intrinsics[f] * 100) / 100;
      this.calibrated = r.intrinsics;
      status("Calibrated from " + r.views + " photos (error " + r.rms_px.toFixed(2) + " px). Save it for this phone.");
      photos.length = 0;
      camera.stop();
      camera = null;
      $("preview").hidden = true;
      $("cb-shoot").disabled = true;
      $("cb-run").disabled = true;
    });
  }

  // --- demo walks ---
  async loadDemoWalks() {
    try {
      const res = await fetch("/api/v1/demo/walks");
      if (!res.ok) return; // this camnavd has none
      const demo = await res.json();
      if (demo.building && demo.building !== this.building.id) return;
      this.walks = demo.walks;
      const select = $("demo-walk");
      const wanted = new URLSearchParams(location.search).get("walk");
      select.replaceChildren(
        ...this.walks.map((w) => {
          const o = document.createElement("option");
          o.value = w.id;
          o.textContent = w.id + (w.to ? " (to " + w.to + ")" : "");
          o.selected = w.id === wanted;
          return o;
        }),
      );
      this.showDemoControls(true);
    } catch {
      this.walks = [];
    }
  }

  async startDemo() {
    const walk = this.walks.find((w) => w.id === $("demo-walk").value) || this.walks[0];
    if (!walk) return;
    if (walk.to) {
      try {
        const res = await fetch("/api/v1/destinations?q=" + encodeURIComponent(walk.to));
        const found = res.ok ? (await res.json()).destinations : [];
        if (found.length) this.choose(found[0]);
      } catch {
        // the walk's destination is also sent by name below
      }
    }
    await this.start(new DemoSource(walk, $("demo-frame")), walk.to);
  }

  // --- the session ---
  async start(source, toName) {
    if (this.session) return;
    const to = this.destination ? this.destination.id : toName;
    if (!to) {
      this.hint("Choose a destination first.");
      return;
    }
    this.speaker.unlock();
    this.setState("connecting");
    this.hint("");
    let intrinsics;
    try {
      this.source = source || new CameraSource($("preview"));
      await this.source.start();
      if (this.source instanceof DemoSource) {
        intrinsics = this.source.intrinsics;
        $("demo-frame").hidden = false;
      } else {
        const chosen = intrinsicsFor(this.source.size.width, this.source.size.height, loadProfile());
        intrinsics = chosen.intrinsics;
        $("preview").hidden = false;
      }
    } catch (err) {
      this.source = null;
      this.setState("idle");
      this.hint("Could not start the camera: " + (err.message || err.name) + ".");
      return;
    }
    this.lastSpoken = null;
    this.inFlight = false;
    this.sentAt = 0;
    const session = new NavSocket(sessionUrl(location), {
      welcome: () => this.pump(session),
      update: (u) => this.onUpdate(u),
      error: (e) => this.onServerError(e),
      closed: (reason) => {
        if (this.session === session) this.stop(reason);
      },
    });
    this.session = session;
    $("start").hidden = true;
    this.showDemoControls(false);
    $("stop").hidden = false;
    try {
      await session.opened;
      session.hello(intrinsics, to);
    } catch (err) {
      this.stop(err.message);
    }
  }

  async pump(session) {
    const interval = 1000 / MAX_FPS;
    while (this.session === session && session.isOpen) {
      const now = performance.now();
      const waiting = this.inFlight && now - this.sentAt < UPDATE_TIMEOUT_MS;
      if (waiting || now - this.sentAt < interval || session.buffered > 0) {
        await sleep(10);
        continue;
      }
      if (this.source.finished) {
        this.hint("The demo walk is over.");
        break;
      }
      let frame;
      try {
        frame = await this.source.grab();
      } catch (err) {
        this.stop("Could not read a frame: " + err.message);
        return;
      }
      if (!frame || this.session !== session || !session.isOpen) {
        await sleep(10);
        continue;
      }
      const header = { t: frame.t };
      if (frame.gravity) header.gravity = frame.gravity;
      if (frame.attitude) header.attitude = frame.attitude;
      if (Number.isFinite(frame.steps)) header.steps = frame.steps;
      session.sendFrame(header, frame.jpeg);
      this.inFlight = true;
      this.sentAt = performance.now();
    }
  }

  onUpdate(u) {
    this.inFlight = false;
    this.setState(u.state);
    $("area").textContent = u.area_name ? "You are in: " + u.area_name : u.position ? "Between areas" : "Where you are is not known yet.";
    const ins = u.instruction;
    const arrow = $("arrow");
    if (ins && u.state !== "locating") {
      $("instruction").textContent = ins.text;
      const deg = ARROW_DEG[ins.action];
      arrow.hidden = deg === undefined;
      if (deg !== undefined) arrow.style.transform = "rotate(" + deg + "deg)";
    } else {
      $("instruction").textContent = u.state === "arrived" ? "You have arrived." : "";
      arrow.hidden = true;
    }
    $("remaining").textContent = u.remaining_m != null && u.state !== "arrived" ? Math.round(u.remaining_m) + " m to go" : "";
    this.hint(u.guidance_error || HINTS[u.state] || "");
    this.plan.show(u, this.destination);
    // Speak each new instruction once (not every change of its distance), and the states a
    // user must act on.
    let key = null;
    let text = null;
    if (u.state === "arrived") [key, text] = ["arrived", "You have arrived."];
    else if (u.state === "lost") [key, text] = ["lost", HINTS.lost];
    else if (ins && u.state === "tracking") [key, text] = [ins.action + "@" + ins.landmark, ins.text];
    if (key && key !== this.lastSpoken) {
      this.lastSpoken = key;
      this.speaker.say(text);
    }
  }

  onServerError(e) {
    this.inFlight = false;
    if (e.code === "UNKNOWN_DESTINATION") {
      this.stop(e.message);
    } else if (e.code !== "RATE_LIMITED") {
      this.hint("The server could not use a frame: " + e.message);
    }
  }

  stop(reason) {
    const session = this.session;
    this.session = null;
    if (session) session.close();
    if (this.source) this.source.stop();
    this.source = null;
    $("preview").hidden = true;
    $("demo-frame").hidden = true;
    $("stop").hidden = true;
    $("start").hidden = false;
    $("start").disabled = !this.destination;
    this.showDemoControls(true);
    if (this.stateName !== "arrived") this.setState("idle");
    this.hint(reason || "");
  }

  showDemoControls(show) {
    $("demo").hidden = !show || this.walks.length === 0;
    $("demo-choice").hidden = !show || this.walks.length < 2;
  }

  setState(state) {
    this.stateName = state;
    const el = $("state");
    el.dataset.state = state;
    el.textContent = STATE_TEXT[state] || state;
  }

  hint(text) {
    $("hint").textContent = text;
  }
}

function sleep(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

new App().init();
