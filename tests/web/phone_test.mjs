// The phone page in headless Chromium, end to end with real parts: camnavd serves a rendered
// building (its cameras as file: sources) and the page's camera is Chromium's fake capture
// device fed from a rendered walk (--use-file-for-fake-video-capture). The phone's accelerometer
// cannot run here: the walk's simulated readings are played to the page as devicemotion events
// (named a stand-in below). The page must locate, draw the route, update the instruction,
// speak each new one and reach "arrived"; the demo-walk mode must do the same through the same
// WebSocket path; no console errors; axe-core finds no WCAG A/AA problem.
//   node phone_test.mjs CAMNAVD RENDER_DIR [SCREENSHOT_DIR]
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, readdirSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import {
  Checks,
  accessibilityProblems,
  launchChromium,
  startCamnavd,
  waitFor,
  watchConsole,
  runTest,
} from "./lib.mjs";

const [camnavd, render, shots] = process.argv.slice(2);
const checks = new Checks("phone page");
const check = checks.check.bind(checks);
const manifest = JSON.parse(readFileSync(join(render, "manifest.json"), "utf8"));
const walk = manifest.sequences.find((s) => s.kind === "walk");
const intrinsics = JSON.parse(readFileSync(join(render, walk.intrinsics), "utf8"));
const sensorLines = readFileSync(join(render, walk.sensors), "utf8")
  .split("\n")
  .filter(Boolean)
  .map((l) => JSON.parse(l));
const gravity = sensorLines.map((l) => l.gravity);

// Chromium plays an MJPEG file at 30 frames per second: each frame of the walk is repeated so
// that the walk plays at its own rate, and it loops at the end.
const scratch = mkdtempSync(join(tmpdir(), "camnav-phone-"));
const repeat = Math.max(1, Math.round(30 / walk.fps));
const frameDir = join(render, walk.frames, "..");
const frames = readdirSync(frameDir).filter((f) => f.endsWith(".jpg")).sort();
const mjpeg = join(scratch, "walk.mjpeg");
writeFileSync(mjpeg, Buffer.concat(frames.flatMap((f) => Array(repeat).fill(readFileSync(join(frameDir, f))))));

const served = ["--building", join(render, "building.json"), "--demo-walks", render];
const { proc, port } = await startCamnavd(camnavd, served);
const base = "http://127.0.0.1:" + port;
// The same over HTTPS, as phones need it, with a certificate made here.
const cert = join(scratch, "camnavd.crt");
const key = join(scratch, "camnavd.key");
execFileSync("openssl", ["req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key, "-out", cert, "-days", "2",
  "-subj", "/CN=localhost", "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"], { stdio: "ignore" });
const secure = await startCamnavd(camnavd, [...served, "--tls-cert", cert, "--tls-key", key]);
const secureBase = "https://127.0.0.1:" + secure.port;
const browser = await launchChromium([
  "--use-fake-ui-for-media-stream",
  "--use-fake-device-for-media-stream",
  "--use-file-for-fake-video-capture=" + mjpeg,
]);

// What the page asks the speech synthesiser to say (headless Chromium has no voices to hear).
const recordSpeech = () => {
  window.__spoken = [];
  const speak = speechSynthesis.speak.bind(speechSynthesis);
  speechSynthesis.speak = (u) => {
    if (u.text) window.__spoken.push(u.text);
    speak(u);
  };
};

/** Runs one navigation on a fresh page; `start` clicks what starts it. Returns the updates. */
async function navigate(name, start, { viewport = { width: 390, height: 844 }, at = base, muted = false } = {}) {
  // The certificate is this test's own: Chromium is told to accept it.
  const page = await browser.newPage({ viewport, deviceScaleFactor: 2, ignoreHTTPSErrors: true });
  const errors = watchConsole(page);
  await page.addInitScript(recordSpeech);
  const updates = [];
  const sockets = [];
  const headers = [];  // the JSON header of each frame the page sent
  page.on("websocket", (ws) => {
    sockets.push(ws.url());
    ws.on("framesent", (f) => {
      if (typeof f.payload === "string") return;
      const n = f.payload.readUInt32BE(0);
      headers.push(JSON.parse(f.payload.subarray(4, 4 + n).toString("utf8")));
    });
    ws.on("framereceived", (f) => {
      if (typeof f.payload !== "string") return;
      const m = JSON.parse(f.payload);
      if (m.type === "update") updates.push(m);
    });
  });
  await page.goto(at + "/");
  await page.waitForFunction(() => document.getElementById("title").textContent !== "camnav");
  const a11y = await accessibilityProblems(page);
  check(a11y.length === 0, name + ": no accessibility problems before starting: " + a11y.join("; "));
  await start(page);
  const state = () => page.textContent("#state");
  const located = await waitFor(async () => (await state()) === "Tracking" || (await state()) === "Arrived", 60000);
  check(located, name + ": the page locates the phone (state Tracking)");
  const routeShown = await waitFor(() => updates.some((u) => u.state === "tracking" && u.route.length > 1), 20000);
  check(routeShown, name + ": a route comes with the position");
  if (shots) await page.screenshot({ path: join(shots, name.replace(/\W+/g, "-") + ".png") });
  const label = await page.getAttribute("#plan", "aria-label");
  check(/you are in/.test(label) && /route/.test(label), name + ": the plan says where the user is and shows the route: " + label);
  const shownInstruction = await page.textContent("#instruction");
  check(/^(In \d+ m, .+\.|Now .+\.|You have arrived\.)$/.test(shownInstruction), name + ": an instruction is shown: " + shownInstruction);
  const arrived = await waitFor(async () => (await state()) === "Arrived", 90000);
  check(arrived, name + ": the page reaches Arrived (last state " + (await state()) + ")");
  check((await page.textContent("#instruction")) === "You have arrived.", name + ": the instruction says so");
  check(/^You are in: /.test(await page.textContent("#area")), name + ": the current area is shown");

  const texts = [...new Set(updates.filter((u) => u.instruction && u.state === "tracking").map((u) => u.instruction.text))];
  check(texts.length >= 2, name + ": the instruction is updated along the walk (" + texts.length + " texts: " + texts.join(" / ") + ")");
  const spoken = await page.evaluate(() => window.__spoken);
  const keys = [];
  for (const u of updates) {
    if (u.state !== "tracking" || !u.instruction) continue;
    const key = u.instruction.action + "@" + u.instruction.landmark;
    if (keys[keys.length - 1] !== key) keys.push(key);
  }
  if (muted) {
    check(spoken.length === 0, name + ": muted, nothing is spoken (" + spoken.join(" / ") + ")");
  } else {
    check(spoken.length >= keys.length + 1 && spoken[spoken.length - 1] === "You have arrived.",
      name + ": speech is requested for each new instruction (" + keys.length + ") and for the arrival: " + spoken.join(" / "));
  }
  const a11yAfter = await accessibilityProblems(page);
  check(a11yAfter.length === 0, name + ": no accessibility problems while navigating: " + a11yAfter.join("; "));
  check(errors.length === 0, name + ": no console errors: " + errors.join("; "));
  const wanted = at.startsWith("https:") ? "wss:" : "ws:";
  check(sockets.length === 1 && sockets[0].startsWith(wanted + "//"), name + ": one " + wanted + " session (" + sockets.join(", ") + ")");
  check((await page.evaluate(() => window.isSecureContext)) === true, name + ": a secure context (the camera is allowed)");
  await page.close();
  updates.headers = headers;
  return updates;
}

await runTest(checks, browser, [["camnavd", proc], ["camnavd with TLS", secure.proc]], async () => {
  // 1. The camera: the fake capture device, the walk's intrinsics entered as this phone's
  // profile, the destination found by typing part of its name.
  const cameraUpdates = await navigate("camera", async (page) => {
    await page.fill("#search", walk.to.slice(0, 5).toLowerCase());
    const option = page.locator("#results button", { hasText: walk.to });
    await option.first().waitFor({ timeout: 5000 });
    await option.first().click();
    check((await page.textContent("#chosen")).includes(walk.to), "camera: the destination is chosen from the search");
    await page.click("#settings summary");
    for (const k of ["width", "height", "fx", "fy", "cx", "cy"]) await page.fill("#k-" + k, String(intrinsics[k]));
    await page.click("#k-save");
    check(/saved camera profile/.test(await page.textContent("#profile-status")), "camera: the camera profile is saved");
    await page.click("#settings summary");
    // Stand-in for the accelerometer (none here): the walk's simulated gravity readings as
    // devicemotion events, 10 a second from the start, in the W3C device axes.
    await page.evaluate((g) => {
      const t0 = performance.now();
      setInterval(() => {
        const i = Math.min(g.length - 1, Math.floor(((performance.now() - t0) / 1000) * 10) % g.length);
        const [x, y, z] = g[i];
        window.dispatchEvent(new DeviceMotionEvent("devicemotion", { accelerationIncludingGravity: { x: -x, y, z }, interval: 100 }));
      }, 100);
    }, gravity);
    await page.click("#start");
  });
  check(cameraUpdates.some((u) => u.fix && u.fix.ok), "camera: fixes from the cameras");
  check(cameraUpdates.every((u) => !u.fix || u.fix.ok || u.fix.error.code), "camera: every refused fix says why");

  // 2. The demo walk: served by camnavd, played through the same WebSocket path, here over
  // HTTPS and WSS, with the voice off.
  const demoUpdates = await navigate("demo walk", async (page) => {
    await page.locator("#demo").waitFor({ state: "visible", timeout: 5000 });
    await page.click("#mute");
    check((await page.textContent("#mute")) === "Voice off" && (await page.getAttribute("#mute", "aria-pressed")) === "true",
      "demo walk: the voice can be turned off");
    await page.click("#demo");
  }, { at: secureBase, muted: true });
  // The page sends a frame when the last one is answered, so a loaded machine sends fewer over the
  // same walk (9 were seen before Arrived); the arrival itself is checked above.
  check(demoUpdates.length >= 5, "demo walk: updates come (" + demoUpdates.length + ")");
  // Each demo frame goes with the walk's own sensor readings (the frame is the one at t).
  const sent = demoUpdates.headers;
  const matching = sent.filter((h) => {
    const line = sensorLines[Math.round((h.t / 1000) * walk.fps)];
    return line && h.attitude && h.attitude.every((v, i) => Math.abs(v - line.attitude[i]) < 1e-9);
  });
  check(sent.length >= 5 && matching.length === sent.length,
    "demo walk: every frame sent has the walk's attitude (" + matching.length + " of " + sent.length + ")");
  // The page sends a frame only when the last one's update is back: the server never has to
  // drop one.
  // The attitude a phone's deviceorientation gives, in the camera's axes: held upright in
  // portrait (beta 90) the back camera looks along the reference's y and the image's down is
  // its -z; turned by alpha 90, along -x; in landscape (the screen turned 90 degrees) the
  // image's right is the reference's -z, its down the reference's -x.
  const probe = await browser.newPage();
  await probe.goto(base + "/");
  const columns = await probe.evaluate(async () => {
    const { attitudeFromOrientation } = await import("/js/sources.js");
    const rotate = ([w, x, y, z], v) => {
      // q v q* for a unit quaternion
      const t = [2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]), 2 * (x * v[1] - y * v[0])];
      return [v[0] + w * t[0] + (y * t[2] - z * t[1]), v[1] + w * t[1] + (z * t[0] - x * t[2]), v[2] + w * t[2] + (x * t[1] - y * t[0])];
    };
    return [[0, 90, 0, 0], [90, 90, 0, 0], [0, 90, 0, 90]].map(([a, b, g, screen]) => {
      const q = attitudeFromOrientation(a, b, g, screen);
      return [rotate(q, [1, 0, 0]), rotate(q, [0, 1, 0]), rotate(q, [0, 0, 1])];
    });
  });
  // Gravity while walking: the phone bounces by 2 m/s² at 2 Hz, sideways and up and down, held
  // upright in portrait (gravity along the image's down, camera y). With the browser's
  // acceleration (without gravity) the bounce is taken out exactly; without it the low-pass
  // filter keeps the reading's tilt within 3 degrees once it has settled (1 s), where the raw
  // accelerometer is up to 12 degrees off.
  const bounce = await probe.evaluate(async () => {
    const { GravitySensor, GRAVITY_TIME_CONSTANT_S } = await import("/js/sources.js");
    const tiltDeg = (r) => (Math.acos(r[1] / Math.hypot(...r)) * 180) / Math.PI;
    const walk = (withAcceleration) => {
      const g = new GravitySensor();
      let worst = 0;
      let worstRaw = 0;
      for (let i = 0; i <= 180; ++i) {
        const t = i / 60;
        const sway = 2 * Math.sin(2 * Math.PI * 2 * t);
        const bob = 2 * Math.cos(2 * Math.PI * 2 * t);
        const ev = { accelerationIncludingGravity: { x: sway, y: 9.81 + bob, z: 0 } };
        if (withAcceleration) ev.acceleration = { x: sway, y: bob, z: 0 };
        g.take(ev, t * 1000);
        if (t >= 1) worst = Math.max(worst, tiltDeg(g.reading));
        worstRaw = Math.max(worstRaw, tiltDeg([-sway, 9.81 + bob, 0]));
      }
      return { worst, worstRaw, last: g.reading };
    };
    const g = new GravitySensor();
    g.take({ accelerationIncludingGravity: { x: 0, y: 9.81, z: 0 } }, 0);
    g.take({ accelerationIncludingGravity: { x: NaN, y: 9.81, z: 0 } }, 10);
    g.take({ accelerationIncludingGravity: null }, 20);
    const kept = g.reading;
    // The phone tilted by 30° while the events stopped for 10 s (20 time constants): the next
    // reading is the new one, not a blend with the old; so is the first bare reading after the
    // browser's acceleration stops coming.
    const tilted = { x: 9.81 * Math.sin(Math.PI / 6), y: 9.81 * Math.cos(Math.PI / 6), z: 0 };
    g.take({ accelerationIncludingGravity: tilted }, 10020);
    const afterGap = tiltDeg(g.reading);
    g.take({ accelerationIncludingGravity: { x: 0, y: 11.81, z: 0 }, acceleration: { x: 0, y: 2, z: 0 } }, 10040);
    g.take({ accelerationIncludingGravity: tilted }, 10060);
    const afterFused = tiltDeg(g.reading);
    return { fused: walk(true), filtered: walk(false), kept, afterGap, afterFused, tau: GRAVITY_TIME_CONSTANT_S };
  });
  check(bounce.fused.worst < 1e-9 && Math.abs(bounce.fused.last[1] - 9.81) < 1e-9,
    "gravity: the browser's acceleration taken out of a walking phone's reading (" + bounce.fused.worst + "°)");
  check(bounce.filtered.worst < 3 && bounce.filtered.worstRaw > 10,
    "gravity: a bare accelerometer filtered to " + bounce.filtered.worst.toFixed(2) + "° of tilt (raw " +
      bounce.filtered.worstRaw.toFixed(1) + "°)");
  check(JSON.stringify(bounce.kept) === JSON.stringify([-0, 9.81, 0]), "gravity: a reading that is not a number is ignored");
  check(Math.abs(bounce.afterGap - 30) < 1e-6 && Math.abs(bounce.afterFused - 30) < 1e-9,
    "gravity: the filter starts again after a gap of " + 10 / bounce.tau + " time constants (" +
      bounce.afterGap.toFixed(6) + "°) and after the browser's acceleration (" + bounce.afterFused.toFixed(6) + "°)");
  // The pedometer: 10 s of walking at 2 steps a second (the phone's acceleration along gravity
  // swinging by 2 m/s² each way, with a sideways sway and noise), upright and tilted by 40°,
  // with and without the browser's acceleration; then 10 s of standing (noise only).
  const counted = await probe.evaluate(async () => {
    const { GravitySensor, StepCounter } = await import("/js/sources.js");
    let seed = 7;
    const noise = () => {
      seed = (seed * 1103515245 + 12345) % 2147483648;
      return (seed / 2147483648 - 0.5) * 0.6; // within +-0.3 m/s²
    };
    const run = (tiltDeg, withAcceleration, walking) => {
      const g = new GravitySensor();
      const steps = new StepCounter(g);
      const c = Math.cos((tiltDeg * Math.PI) / 180);
      const s = Math.sin((tiltDeg * Math.PI) / 180);
      for (let i = 0; i <= 600; ++i) {
        const t = i / 60;
        const up = walking ? 2 * Math.sin(2 * Math.PI * 2 * t) : 0;
        const side = walking ? 1 * Math.sin(2 * Math.PI * 1 * t) : 0;
        // Gravity's reading (up, 9.81) turned by the tilt about the device's z axis.
        const lin = [side * c + up * s + noise(), -side * s + up * c + noise(), noise()];
        const grav = [9.81 * s, 9.81 * c, 0];
        const ev = { accelerationIncludingGravity: { x: grav[0] + lin[0], y: grav[1] + lin[1], z: grav[2] + lin[2] } };
        if (withAcceleration) ev.acceleration = { x: lin[0], y: lin[1], z: lin[2] };
        g.take(ev, t * 1000);
        steps.take(ev, t * 1000);
      }
      steps.take({ accelerationIncludingGravity: { x: NaN, y: 30, z: 0 } }, 10100);
      return steps.count;
    };
    return {
      upright: run(0, true, true),
      tilted: run(40, true, true),
      filtered: run(0, false, true),
      tiltedFiltered: run(40, false, true),
      standing: run(0, false, false),
    };
  });
  check([counted.upright, counted.tilted, counted.filtered, counted.tiltedFiltered].every((n) => Math.abs(n - 20) <= 1),
    "steps: 20 steps counted as " + [counted.upright, counted.tilted, counted.filtered, counted.tiltedFiltered].join(", ") +
      " (upright, tilted, and both from a bare accelerometer)");
  check(counted.standing === 0, "steps: none while standing (" + counted.standing + ")");
  await probe.close();
  const near = (u, v) => u.every((x, i) => Math.abs(x - v[i]) < 1e-9);
  check(near(columns[0][2], [0, 1, 0]) && near(columns[0][1], [0, 0, -1]) && near(columns[0][0], [1, 0, 0]),
    "attitude: upright in portrait " + JSON.stringify(columns[0]));
  check(near(columns[1][2], [-1, 0, 0]) && near(columns[1][1], [0, 0, -1]), "attitude: turned by alpha " + JSON.stringify(columns[1]));
  check(near(columns[2][2], [0, 1, 0]) && near(columns[2][0], [0, 0, -1]) && near(columns[2][1], [-1, 0, 0]),
    "attitude: in landscape " + JSON.stringify(columns[2]));
  for (const [name, ups] of [["camera", cameraUpdates], ["demo walk", demoUpdates]]) {
    const dropped = ups.reduce((n, u) => n + u.dropped, 0);
    check(dropped === 0, name + ": no frame dropped by the server (" + dropped + ")");
  }
});
