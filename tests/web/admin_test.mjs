// The admin page in headless Chromium against a real camnavd (file: cameras from a rendered
// building, a real SQLite folder, a token file): camera health shows the cameras online, a
// camera's latest frame only after signing in and on request, a bad upload lists every problem
// with its path, a good one becomes version 2, rollback, an open WebSocket session is listed;
// no unexpected console errors; axe-core finds no WCAG A/AA problem.
//   node admin_test.mjs CAMNAVD RENDER_DIR [SCREENSHOT_DIR]
import { mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { randomBytes } from "node:crypto";
import { Checks, accessibilityProblems, launchChromium, startCamnavd, waitFor, watchConsole, runTest } from "./lib.mjs";

const [camnavd, render, shots] = process.argv.slice(2);
const checks = new Checks("admin page");
const check = checks.check.bind(checks);
const scratch = mkdtempSync(join(tmpdir(), "camnav-admin-"));
const token = "adm-" + randomBytes(12).toString("hex");
writeFileSync(join(scratch, "token"), token + "\n");
const buildingPath = join(render, "building.json");
const building = JSON.parse(readFileSync(buildingPath, "utf8"));

const { proc, port } = await startCamnavd(camnavd, [
  "--building", buildingPath, "--data", join(scratch, "data"), "--admin-token-file", join(scratch, "token"),
  "--demo-walks", render,
]);
const base = "http://127.0.0.1:" + port;
const browser = await launchChromium();
await runTest(checks, browser, [["camnavd", proc]], async () => {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const errors = watchConsole(page);
  await page.goto(base + "/admin");
  await waitFor(async () => (await page.title()).startsWith(building.name), 10000);
  check((await page.title()) === building.name + " · camnav admin", "the page names the building: " + (await page.title()));

  const online = await waitFor(async () => (await page.locator("#cameras td.health-online").count()) === building.cameras.length, 20000);
  check(online, "camera health: all " + building.cameras.length + " cameras online");
  check(/^\d+ of \d+ cameras online\.$/.test(await page.textContent("#cameras-summary")), "a camera summary: " + (await page.textContent("#cameras-summary")));
  check(await page.locator("#cameras button").first().isDisabled(), "no frame can be asked for before signing in");
  check(await page.locator("#building-file").isDisabled(), "no upload before signing in");
  const a11y = await accessibilityProblems(page);
  check(a11y.length === 0, "no accessibility problems: " + a11y.join("; "));

  // A wrong token: refused, said so.
  await page.fill("#token", "wrong-token-0123456789");
  await page.click("#signin-form button[type=submit]");
  await page.waitForFunction(() => document.getElementById("signin-problem").textContent !== "");
  check(/token is wrong/.test(await page.textContent("#signin-problem")), "a wrong token is refused: " + (await page.textContent("#signin-problem")));
  await page.fill("#token", token);
  await page.click("#signin-form button[type=submit]");
  await waitFor(async () => (await page.textContent("#who")) === "Signed in", 5000);
  check((await page.textContent("#who")) === "Signed in", "the right token signs in");
  await waitFor(async () => (await page.locator("#versions tbody tr").count()) === 1, 5000);
  check((await page.locator("#versions tbody tr").count()) === 1, "one stored version is listed");

  // A camera's latest frame, on request only.
  check(!(await page.isVisible("#snapshot-img")), "no camera frame is shown before it is asked for");
  await page.locator("#cameras tr[data-camera='cam-lobby'] button").click();
  const shown = await waitFor(() => page.evaluate(() => {
    const img = document.getElementById("snapshot-img");
    return img.complete && img.naturalWidth > 0 && !img.hidden ? img.naturalWidth : 0;
  }), 5000);
  check(shown > 0 && shown <= 480, "the lobby camera's latest frame is shown, as a thumbnail (" + shown + " px wide)");

  // A bad building file: every problem listed with its path; nothing stored.
  const bad = JSON.parse(JSON.stringify(building));
  bad.links[0].from = "nowhere";
  bad.areas[0].polygon = [[0, 0], [1, 1]];
  bad.cameras[0].intrinsics.fx = -1;
  await page.setInputFiles("#building-file", { name: "bad.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(bad)) });
  await page.click("#upload-form button[type=submit]");
  await waitFor(async () => (await page.locator("#problems li").count()) > 0, 5000);
  const problems = await page.locator("#problems li").allTextContents();
  check(problems.length >= 3, "the bad upload's problems are all listed (" + problems.length + "): " + problems.join(" | "));
  for (const p of ["/links/0/from", "/areas/0/polygon", "/cameras/0/intrinsics/fx"]) {
    check(problems.some((t) => t.startsWith(p)), "a problem at " + p + " is named by its path");
  }
  check(/not stored/.test(await page.textContent("#upload-result")), "it says the file was not stored");
  check((await page.locator("#versions tbody tr").count()) === 1, "still one version");

  // A good one: version 2, served; then rollback to 1.
  const renamed = { ...building, name: building.name + ", version 2" };
  await page.setInputFiles("#building-file", { name: "v2.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(renamed)) });
  await page.click("#upload-form button[type=submit]");
  await waitFor(async () => /Version 2/.test(await page.textContent("#upload-result")), 10000);
  check(/Version 2 of .* is now served/.test(await page.textContent("#upload-result")), "a good upload becomes version 2: " + (await page.textContent("#upload-result")));
  check((await page.locator("#problems li").count()) === 0, "and lists no problems");
  await waitFor(async () => (await page.locator("#versions tbody tr").count()) === 2, 5000);
  check((await page.locator("#versions tbody tr").count()) === 2, "two versions are listed");
  await page.getByRole("button", { name: "Roll back to 1" }).click();
  await waitFor(async () => /served again/.test(await page.textContent("#versions-status")), 5000);
  check(/Version 1 is served again/.test(await page.textContent("#versions-status")), "rollback to version 1");
  const served = await (await fetch(base + "/api/v1/building")).json();
  check(served.name === building.name, "version 1 is what camnavd serves");

  // An open session is listed (a real WebSocket client: this page's browser, sending the
  // rendered walk's frames one by one); when it ends, its map points are in the semantic map.
  check(/^0 points/.test(await page.textContent("#semantic-summary")), "the semantic map starts empty");
  await page.evaluate(async () => {
    const walk = (await (await fetch("/api/v1/demo/walks")).json()).walks[0];
    const ws = new WebSocket("ws://" + location.host + "/api/v1/ws");
    ws.binaryType = "arraybuffer";
    const next = () => new Promise((resolve) => (ws.onmessage = (e) => resolve(JSON.parse(e.data))));
    await new Promise((resolve) => (ws.onopen = resolve));
    ws.send(JSON.stringify({ type: "hello", intrinsics: walk.intrinsics, to: walk.to }));
    await next();
    window.__walked = 0;
    window.__walk = (async () => {
      for (let i = 0; i < walk.frames; i++) {
        const jpeg = new Uint8Array(await (await fetch("/api/v1/demo/walks/" + walk.id + "/frames/" + i)).arrayBuffer());
        const head = new TextEncoder().encode(JSON.stringify({ t: (i * 1000) / walk.fps, gravity: walk.gravity[i] }));
        const msg = new Uint8Array(4 + head.length + jpeg.length);
        new DataView(msg.buffer).setUint32(0, head.length);
        msg.set(head, 4);
        msg.set(jpeg, 4 + head.length);
        ws.send(msg.buffer);
        await next();
        window.__walked = i + 1;
      }
      ws.close();
    })();
  });
  const listed = await waitFor(async () => (await page.locator("#sessions tbody tr").count()) === 1, 8000);
  check(listed, "the open session is listed");
  check(/reception/i.test(await page.textContent("#sessions tbody tr")), "with its destination");
  await page.evaluate(() => window.__walk);
  const mapped = await waitFor(async () => {
    await page.click("#semantic-refresh");
    await page.waitForTimeout(300);
    return /^[1-9]\d* points/.test(await page.textContent("#semantic-summary"));
  }, 10000, 500);
  check(mapped, "after the session the semantic map has its points: " + (await page.textContent("#semantic-summary")));
  const rows = await page.locator("#semantic-counts tbody tr").allTextContents();
  check(rows.some((r) => /^Lobby\d+$/.test(r)), "points per area, the lobby among them: " + rows.join(" | "));
  check(/Semantic map of floor L2: \d+ points/.test(await page.getAttribute("#semantic-plan", "aria-label")), "the plan says what it shows");
  if (shots) await page.screenshot({ path: join(shots, "admin.png"), fullPage: true });

  const a11yAfter = await accessibilityProblems(page);
  check(a11yAfter.length === 0, "no accessibility problems after use: " + a11yAfter.join("; "));
  // Chromium reports the refused wrong token (401) and the refused bad upload (422) as console
  // errors of their own: those two are expected, nothing else is.
  const unexpected = errors.filter((e) => !/status of (401|422)/.test(e));
  check(errors.length - unexpected.length <= 2, "only the two refused requests are logged as failed");
  check(unexpected.length === 0, "no other console errors: " + unexpected.join("; "));
});
