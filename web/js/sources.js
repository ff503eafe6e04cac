// Where phone frames come from: the rear camera (getUserMedia) or a rendered demo walk served by
// camnavd. Both give the same thing to the session loop: a JPEG, its capture time, the gravity
// reading, and the intrinsics of the images they give.

const PROFILE_KEY = "camnav.intrinsics";
// A typical phone main camera (about 26 mm equivalent): 65 degrees across the longer side.
export const DEFAULT_HFOV_DEG = 65;
// Frames are sent at most this large on their longer side (JPEG size and server time).
const MAX_SEND_SIDE = 960;
const JPEG_QUALITY = 0.8;

/** Intrinsics for an image of width x height from a horizontal field of view on its longer side. */
export function defaultIntrinsics(width, height, hfovDeg = DEFAULT_HFOV_DEG) {
  const f = Math.max(width, height) / 2 / Math.tan((hfovDeg * Math.PI) / 360);
  return { width, height, fx: f, fy: f, cx: width / 2, cy: height / 2, distortion: [0, 0, 0, 0, 0] };
}

/** The same camera's intrinsics for images scaled to width x height (same aspect ratio). */
export function scaleIntrinsics(k, width, height) {
  const sx = width / k.width;
  const sy = height / k.height;
  return {
    width,
    height,
    fx: k.fx * sx,
    fy: k.fy * sy,
    cx: k.cx * sx,
    cy: k.cy * sy,
    distortion: k.distortion || [0, 0, 0, 0, 0],
  };
}

/** Checks intrinsics a person typed; the problem as text, or null. */
export function intrinsicsProblem(k) {
  for (const key of ["width", "height", "fx", "fy", "cx", "cy"]) {
    if (!Number.isFinite(k[key]) || k[key] <= 0) return key + " must be a positive number";
  }
  if (k.cx >= k.width || k.cy >= k.height) return "the centre (cx, cy) must lie inside the image";
  if (k.fx > 20 * k.width) return "fx is implausibly large for this width";
  return null;
}

/** This device's saved camera profile, or null. */
export function loadProfile(storage = window.localStorage) {
  try {
    const k = JSON.parse(storage.getItem(PROFILE_KEY) || "null");
    return k && !intrinsicsProblem(k) ? k : null;
  } catch {
    return null;
  }
}

export function saveProfile(k, storage = window.localStorage) {
  storage.setItem(PROFILE_KEY, JSON.stringify(k));
}

export function clearProfile(storage = window.localStorage) {
  storage.removeItem(PROFILE_KEY);
}

/**
 * The intrinsics to send for images of width x height: the saved profile scaled to them when its
 * aspect ratio matches (within 1 %), else the default.
 */
export function intrinsicsFor(width, height, profile) {
  if (profile && Math.abs(profile.width / profile.height - width / height) < 0.01 * (width / height)) {
    return { intrinsics: scaleIntrinsics(profile, width, height), fromProfile: true };
  }
  return { intrinsics: defaultIntrinsics(width, height), fromProfile: false };
}

/**
 * Listens to a sensor's window events (`eventClass` the browser's event type, undefined where it
 * has none), first asking for the permission where the browser requires it (iOS: from a tap).
 * True when listening.
 */
async function listenToSensor(eventClass, name, handler) {
  if (eventClass === undefined) return false;
  if (typeof eventClass.requestPermission === "function") {
    try {
      if ((await eventClass.requestPermission()) !== "granted") return false;
    } catch {
      return false;
    }
  }
  window.addEventListener(name, handler);
  return true;
}

/** Whether `v` has finite x, y and z. */
function finite3(v) {
  return !!v && [v.x, v.y, v.z].every(Number.isFinite);
}

/** How far the screen (and the image) is turned against the device, degrees. */
function screenAngleDeg() {
  return (screen.orientation && screen.orientation.angle) || window.orientation || 0;
}

/** Time constant (s) of the low-pass filter that takes gravity from a bare accelerometer. */
export const GRAVITY_TIME_CONSTANT_S = 0.5;

/**
 * Gravity, as the direction it pulls in the phone camera's axes (OpenCV: x right, y down, z out
 * of the back camera), m/s². The W3C device frame is x right, y up the screen, z out of the
 * screen, and accelerationIncludingGravity points up at rest, so in portrait:
 * gravity_cam = (-a.x, a.y, a.z); other screen orientations rotate x and y.
 *
 * accelerationIncludingGravity also holds the user's own acceleration: walking, the phone
 * bounces by 1-3 m/s² at the pace of the steps, which would tilt the reading by 6-17°
 * (camnavd takes it as the camera's tilt to about a degree). Where the browser also gives
 * `acceleration` (the same without gravity, from its sensor fusion), gravity is the difference;
 * otherwise the readings are low-pass filtered (GRAVITY_TIME_CONSTANT_S), which takes a 2 Hz
 * bounce down to a sixth.
 */
export class GravitySensor {
  constructor() {
    this.reading = null;
    this.filtered = null; // the low-pass filter's state, W3C device axes
    this.onMotion = (ev) => this.take(ev, performance.now());
  }

  /** One devicemotion event at `now` (ms). */
  take(ev, now) {
    const a = ev.accelerationIncludingGravity;
    if (!finite3(a)) return;
    const raw = [a.x, a.y, a.z];
    let g;
    if (finite3(ev.acceleration)) {
      g = [a.x - ev.acceleration.x, a.y - ev.acceleration.y, a.z - ev.acceleration.z];
      this.filtered = null;
    } else {
      // (The first reading is taken as it is; after a gap of many time constants, nearly so.)
      const before = this.filtered || raw;
      const dt = this.filtered ? Math.max(0, now - this.filteredAt) / 1000 : 0;
      const w = 1 - Math.exp(-dt / GRAVITY_TIME_CONSTANT_S);
      this.filtered = before.map((f, i) => f + w * (raw[i] - f));
      this.filteredAt = now;
      g = this.filtered;
    }
    // The reading along the image's right and up: the screen (and the image) is turned against
    // the device.
    const r = (screenAngleDeg() * Math.PI) / 180;
    const dx = g[0] * Math.cos(r) - g[1] * Math.sin(r);
    const dy = g[0] * Math.sin(r) + g[1] * Math.cos(r);
    this.reading = [-dx, dy, g[2]];
    this.deviceGravity = g;
    this.at = now;
  }

  /** Asks for the motion sensor where the browser requires it (iOS); call from a tap. */
  async start() {
    return listenToSensor(typeof DeviceMotionEvent === "undefined" ? undefined : DeviceMotionEvent, "devicemotion", this.onMotion);
  }

  stop() {
    window.removeEventListener("devicemotion", this.onMotion);
    this.reading = null;
    this.filtered = null;
    this.deviceGravity = null;
  }

  /** The latest reading when it is under half a second old. */
  current() {
    return this.reading && performance.now() - this.at < 500 ? this.reading : null;
  }
}

/**
 * The phone's attitude as camnavd takes it: a unit quaternion [w, x, y, z] turning the phone
 * camera's axes (x right, y down, z out of the back camera, in the image as shown) into the
 * frame of a deviceorientation event (alpha, beta, gamma in degrees: the device frame is
 * Rz(alpha) Rx(beta) Ry(gamma) of it), with the screen turned by `screenAngle` degrees.
 */
export function attitudeFromOrientation(alpha, beta, gamma, screenAngle = 0) {
  const d = Math.PI / 180;
  const [ca, sa, cb, sb, cg, sg] = [Math.cos(alpha * d), Math.sin(alpha * d), Math.cos(beta * d), Math.sin(beta * d), Math.cos(gamma * d), Math.sin(gamma * d)];
  // ref_from_device = Rz(alpha) Rx(beta) Ry(gamma)
  const m = [
    [ca * cg - sa * sb * sg, -sa * cb, ca * sg + sa * sb * cg],
    [sa * cg + ca * sb * sg, ca * cb, sa * sg - ca * sb * cg],
    [-cb * sg, sb, cb * cg],
  ];
  // device_from_cam: the image's right and down on the turned screen, the back camera's axis.
  const r = screenAngle * d;
  const right = [Math.cos(r), -Math.sin(r), 0];
  const down = [-Math.sin(r), -Math.cos(r), 0];
  const back = [0, 0, -1];
  const col = (v) => [0, 1, 2].map((i) => m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2]);
  const [x, y, z] = [col(right), col(down), col(back)];
  // The rotation matrix with columns x, y, z as a quaternion (Shepperd's method).
  const R = [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]];
  const tr = R[0][0] + R[1][1] + R[2][2];
  let q;
  if (tr > 0) {
    const s = 2 * Math.sqrt(1 + tr);
    q = [s / 4, (R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s];
  } else if (R[0][0] > R[1][1] && R[0][0] > R[2][2]) {
    const s = 2 * Math.sqrt(1 + R[0][0] - R[1][1] - R[2][2]);
    q = [(R[2][1] - R[1][2]) / s, s / 4, (R[0][1] + R[1][0]) / s, (R[0][2] + R[2][0]) / s];
  } else if (R[1][1] > R[2][2]) {
    const s = 2 * Math.sqrt(1 + R[1][1] - R[0][0] - R[2][2]);
    q = [(R[0][2] - R[2][0]) / s, (R[0][1] + R[1][0]) / s, s / 4, (R[1][2] + R[2][1]) / s];
  } else {
    const s = 2 * Math.sqrt(1 + R[2][2] - R[0][0] - R[1][1]);
    q = [(R[1][0] - R[0][1]) / s, (R[0][2] + R[2][0]) / s, (R[1][2] + R[2][1]) / s, s / 4];
  }
  const n = Math.hypot(...q);
  return q.map((v) => v / n);
}

/**
 * The gyroscope's orientation (deviceorientation events: without a compass, a reference of
 * arbitrary heading that drifts slowly; camnavd uses only its change from frame to frame).
 */
export class AttitudeSensor {
  constructor() {
    this.reading = null;
    this.onOrientation = (ev) => {
      if (ev.alpha == null || ev.beta == null || ev.gamma == null) return;
      this.reading = attitudeFromOrientation(ev.alpha, ev.beta, ev.gamma, screenAngleDeg());
      this.at = performance.now();
    };
  }

  /** Asks for the orientation sensor where the browser requires it (iOS); call from a tap. */
  async start() {
    return listenToSensor(
      typeof DeviceOrientationEvent === "undefined" ? undefined : DeviceOrientationEvent,
      "deviceorientation",
      this.onOrientation,
    );
  }

  stop() {
    window.removeEventListener("deviceorientation", this.onOrientation);
    this.reading = null;
  }

  /** The latest reading when it is under a tenth of a second old (the phone may be turning). */
  current() {
    return this.reading && performance.now() - this.at < 100 ? this.reading : null;
  }
}

/** The rear camera, shown in `video`; frames encoded through an offscreen canvas. */
/** A step: the acceleration along gravity (gravity taken out) rising past this, m/s². */
export const STEP_RISE_MS2 = 1.0;
/** Steps closer together than this (ms) are one: a person walks at most 4 steps a second. */
export const STEP_MIN_INTERVAL_MS = 250;

/**
 * The phone's pedometer, counted from devicemotion: a walking phone's acceleration along gravity
 * swings up and down once a step (1-3 m/s² each way); a step is counted when it rises past
 * STEP_RISE_MS2 after having been below zero, at most one each STEP_MIN_INTERVAL_MS. Gravity is
 * the GravitySensor's (its listener must run first, on the same events). camnavd takes the count
 * as a step counter's (only its change is used).
 */
export class StepCounter {
  constructor(gravity) {
    this.gravity = gravity;
    this.count = 0;
    this.armed = false;
    this.lastStep = -Infinity;
    this.onMotion = (ev) => this.take(ev, performance.now());
  }

  /** One devicemotion event at `now` (ms), after the GravitySensor took it. */
  take(ev, now) {
    const a = ev.accelerationIncludingGravity;
    const g = this.gravity.deviceGravity;
    if (!finite3(a) || !g) return;
    const n = Math.hypot(g[0], g[1], g[2]);
    if (!(n > 1)) return;
    const up = ((a.x - g[0]) * g[0] + (a.y - g[1]) * g[1] + (a.z - g[2]) * g[2]) / n;
    if (up < 0) {
      this.armed = true;
    } else if (this.armed && up > STEP_RISE_MS2 && now - this.lastStep >= STEP_MIN_INTERVAL_MS) {
      this.count += 1;
      this.lastStep = now;
      this.armed = false;
    }
    this.at = now;
  }

  start() {
    window.addEventListener("devicemotion", this.onMotion);
  }

  stop() {
    window.removeEventListener("devicemotion", this.onMotion);
    this.at = undefined;
  }

  /** The count while the motion sensor reports (a reading under half a second old). */
  current() {
    return this.at !== undefined && performance.now() - this.at < 500 ? this.count : null;
  }
}

export class CameraSource {
  constructor(video) {
    this.video = video;
    this.canvas = document.createElement("canvas");
    this.gravity = new GravitySensor();
    this.attitude = new AttitudeSensor();
    this.steps = new StepCounter(this.gravity);
    this.label = "camera";
  }

  async start() {
    if (!navigator.mediaDevices || !navigator.mediaDevices.getUserMedia) {
      throw new Error(
        window.isSecureContext
          ? "this browser cannot use the camera"
          : "the camera needs a secure page: open camnav over https://",
      );
    }
    this.stream = await navigator.mediaDevices.getUserMedia({
      audio: false,
      video: { facingMode: { ideal: "environment" }, width: { ideal: 1280 }, height: { ideal: 720 } },
    });
    this.video.srcObject = this.stream;
    this.video.muted = true;
    this.video.setAttribute("playsinline", "");
    await this.video.play();
    await this.gravity.start();
    this.steps.start(); // (after the gravity's listener: it reads that gravity)
    await this.attitude.start();
    const w = this.video.videoWidth;
    const h = this.video.videoHeight;
    const s = Math.min(1, MAX_SEND_SIDE / Math.max(w, h));
    this.canvas.width = Math.round(w * s);
    this.canvas.height = Math.round(h * s);
  }

  get size() {
    return { width: this.canvas.width, height: this.canvas.height };
  }

  /** The current camera image as a JPEG, or null when the video has no frame yet. */
  async grab() {
    if (this.video.readyState < 2) return null;
    const ctx = this.canvas.getContext("2d");
    ctx.drawImage(this.video, 0, 0, this.canvas.width, this.canvas.height);
    const blob = await new Promise((resolve) => this.canvas.toBlob(resolve, "image/jpeg", JPEG_QUALITY));
    if (!blob) return null;
    return {
      jpeg: await blob.arrayBuffer(),
      t: Math.round(performance.timeOrigin + performance.now()),
      gravity: this.gravity.current(),
      attitude: this.attitude.current(),
      steps: this.steps.current(),
    };
  }

  stop() {
    this.steps.stop();
    this.gravity.stop();
    this.attitude.stop();
    if (this.stream) this.stream.getTracks().forEach((t) => t.stop());
    this.video.srcObject = null;
  }
}

/**
 * A rendered walk from camnavd (GET /api/v1/demo/walks): played in real time from start(), the
 * frame of the current moment fetched and shown in `img`, with the walk's gravity and attitude
 * readings.
 */
export class DemoSource {
  constructor(walk, img) {
    this.walk = walk;
    this.img = img;
    this.label = "demo walk";
    this.intrinsics = walk.intrinsics;
  }

  async start() {
    this.started = performance.now();
  }

  get size() {
    return { width: this.walk.intrinsics.width, height: this.walk.intrinsics.height };
  }

  /** True once the walk's last frame has been played. */
  get finished() {
    return this.index() >= this.walk.frames;
  }

  index() {
    return Math.floor(((performance.now() - this.started) / 1000) * this.walk.fps);
  }

  async grab() {
    const i = Math.min(this.index(), this.walk.frames - 1);
    if (i === this.last) return null;
    this.last = i;
    const res = await fetch("/api/v1/demo/walks/" + encodeURIComponent(this.walk.id) + "/frames/" + i);
    if (!res.ok) throw new Error("demo frame " + i + ": the server answered " + res.status);
    const jpeg = await res.arrayBuffer();
    if (this.url) URL.revokeObjectURL(this.url);
    this.url = URL.createObjectURL(new Blob([jpeg], { type: "image/jpeg" }));
    this.img.src = this.url;
    const gravity = this.walk.gravity ? this.walk.gravity[i] : null;
    const attitude = this.walk.attitude ? this.walk.attitude[i] : null;
    const steps = this.walk.steps ? this.walk.steps[i] : null;
    return { jpeg, t: Math.round((i / this.walk.fps) * 1000), gravity, attitude, steps };
  }

  stop() {
    if (this.url) URL.revokeObjectURL(this.url);
    this.url = null;
  }
}
