// The phone page's chessboard calibration in headless Chromium: the fake camera plays OpenCV's
// sample chessboard photos (Debian's opencv-doc, left01..14.jpg, a 9 x 6 board), the page takes
// a photo of each, camnavd fits the camera, and the page fills and saves this phone's profile.
// The result must match the intrinsics shipped with the photos (left_intrinsics.yml).
//   node calibration_test.mjs CAMNAVD RENDER_DIR
import { existsSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { Checks, accessibilityProblems, launchChromium, startCamnavd, waitFor, watchConsole, runTest } from "./lib.mjs";

const [camnavd, render] = process.argv.slice(2);
const checks = new Checks("calibration");
const check = checks.check.bind(checks);
const data = "/usr/share/doc/opencv-doc/examples/data";
const photos = Array.from({ length: 14 }, (_, i) => join(data, "left" + String(i + 1).padStart(2, "0") + ".jpg")).filter(existsSync);
// The reference: fx = fy (the shipped calibration held the aspect ratio) and the centre.
const shipped = readFileSync(join(data, "left_intrinsics.yml"), "utf8");
const matrix = shipped.match(/camera_matrix:[\s\S]*?data: \[([^\]]*)\]/)[1].split(",").map(Number);
const [fx, cx, cy] = [matrix[0], matrix[2], matrix[5]];

// Each photo for one second of Chromium's 30 frame/s MJPEG playback.
const scratch = mkdtempSync(join(tmpdir(), "camnav-calibration-"));
const mjpeg = join(scratch, "chessboard.mjpeg");
writeFileSync(mjpeg, Buffer.concat(photos.flatMap((p) => Array(30).fill(readFileSync(p)))));

const { proc, port } = await startCamnavd(camnavd, ["--building", join(render, "building.json")]);
const browser = await launchChromium(["--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream",
  "--use-file-for-fake-video-capture=" + mjpeg]);
await runTest(checks, browser, [["camnavd", proc]], async () => {
  check(photos.length >= 10, "OpenCV's sample chessboard photos are there (" + photos.length + ")");
  const page = await browser.newPage({ viewport: { width: 390, height: 844 } });
  const errors = watchConsole(page);
  await page.goto("http://127.0.0.1:" + port + "/");
  await page.click("#settings summary");
  await page.click("#cb-camera");
  await waitFor(async () => !(await page.locator("#cb-shoot").isDisabled()), 10000);
  check(!(await page.locator("#cb-shoot").isDisabled()), "the camera opens for calibration");
  // One photo a second, a little after each photo starts showing, for one pass over them.
  await page.waitForTimeout(500);
  for (let i = 0; i < photos.length; i++) {
    await page.click("#cb-shoot");
    await page.waitForTimeout(1000);
  }
  check(new RegExp("^" + photos.length + " photos taken").test(await page.textContent("#cb-status")), "a photo per view: " + (await page.textContent("#cb-status")));
  await page.click("#cb-run");
  await waitFor(async () => /^(Calibrated|Not calibrated|Could not)/.test(await page.textContent("#cb-status")), 30000);
  const status = await page.textContent("#cb-status");
  check(/^Calibrated from \d+ photos \(error 0\.\d+ px\)/.test(status), "the server fits the camera: " + status);
  const got = {};
  for (const f of ["width", "height", "fx", "fy", "cx", "cy"]) got[f] = Number(await page.inputValue("#k-" + f));
  check(got.width === 640 && got.height === 480, "at the photos' size");
  check(Math.abs(got.fx - fx) < 0.02 * fx && Math.abs(got.fy - fx) < 0.02 * fx,
    "focal lengths within 2 % of OpenCV's shipped calibration: " + got.fx + ", " + got.fy + " vs " + fx.toFixed(1));
  check(Math.abs(got.cx - cx) < 6 && Math.abs(got.cy - cy) < 6, "centre within 6 px: " + got.cx + ", " + got.cy + " vs " + cx.toFixed(1) + ", " + cy.toFixed(1));
  await page.click("#k-save");
  const saved = await page.evaluate(() => JSON.parse(localStorage.getItem("camnav.intrinsics")));
  check(saved && saved.fx === got.fx && saved.distortion[0] < -0.1, "saved as this phone's profile, with its distortion (k1 " + (saved && saved.distortion[0]) + ")");
  check(/saved camera profile/.test(await page.textContent("#profile-status")), "the page says it uses the saved profile");
  const a11y = await accessibilityProblems(page);
  check(a11y.length === 0, "no accessibility problems: " + a11y.join("; "));
  check(errors.length === 0, "no console errors: " + errors.join("; "));
});
