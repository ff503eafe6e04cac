// Shared parts of the browser tests: camnavd started on a free port, Debian's Chromium through
// playwright-core, an accessibility check with axe-core, and a tally of checks.
import { spawn } from "node:child_process";
import { createInterface } from "node:readline";
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";
import { chromium } from "playwright-core";

const require = createRequire(import.meta.url);
export const CHROMIUM = process.env.CAMNAV_CHROMIUM || "/usr/bin/chromium";

export class Checks {
  constructor(name) {
    this.name = name;
    this.failed = 0;
    this.passed = 0;
  }

  check(ok, what) {
    if (ok) this.passed++;
    else this.failed++;
    console.log((ok ? "ok   " : "FAIL ") + what);
    return ok;
  }

  done() {
    console.log(this.name + ": " + this.passed + " passed, " + this.failed + " failed");
    process.exit(this.failed ? 1 : 0);
  }
}

/** Starts `camnavd --listen 127.0.0.1:0 ARGS` and resolves {proc, port, logs} once it listens. */
export function startCamnavd(camnavd, args, timeoutMs = 20000) {
  return new Promise((resolve, reject) => {
    const proc = spawn(camnavd, ["--listen", "127.0.0.1:0", ...args], { stdio: ["ignore", "pipe", "pipe"] });
    const logs = [];
    let stderr = "";
    proc.stderr.on("data", (d) => (stderr += d));
    const timer = setTimeout(() => {
      proc.kill("SIGKILL");
      reject(new Error("camnavd did not start: " + stderr));
    }, timeoutMs);
    proc.on("exit", (code) => {
      clearTimeout(timer);
      reject(new Error("camnavd exited with " + code + ": " + stderr));
    });
    createInterface({ input: proc.stdout }).on("line", (line) => {
      logs.push(line);
      let entry;
      try {
        entry = JSON.parse(line);
      } catch {
        return;
      }
      if (entry.msg === "listening") {
        clearTimeout(timer);
        proc.removeAllListeners("exit");
        resolve({ proc, port: entry.port, logs });
      }
    });
  });
}

/**
 * Runs a test's body, then closes the browser, stops each camnavd ([name, process] pairs,
 * checking each exits cleanly) and exits with the tally. An exception fails the test.
 */
export async function runTest(checks, browser, daemons, body) {
  try {
    await body();
  } catch (err) {
    checks.check(false, "the test ran to its end: " + err.stack);
  } finally {
    await browser.close();
    for (const [name, proc] of daemons) checks.check((await stopCamnavd(proc)) === 0, name + " stops cleanly");
  }
  checks.done();
}

/** Stops camnavd with SIGTERM and resolves with its exit code. */
export function stopCamnavd(proc) {
  return new Promise((resolve) => {
    if (proc.exitCode !== null) return resolve(proc.exitCode);
    proc.on("exit", (code) => resolve(code));
    proc.kill("SIGTERM");
  });
}

/** Debian's Chromium, headless; `args` are extra switches. */
export function launchChromium(args = []) {
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    // The tests run as root in CI: Chromium refuses its sandbox then.
    args: ["--no-sandbox", "--disable-gpu", ...args],
  });
}

/** Collects console errors and uncaught exceptions of a page. */
export function watchConsole(page) {
  const errors = [];
  page.on("console", (m) => {
    if (m.type() === "error") errors.push(m.text() + " (" + (m.location().url || "") + ")");
  });
  page.on("pageerror", (e) => errors.push("uncaught: " + e.message));
  return errors;
}

/**
 * axe-core's WCAG 2 A/AA rules (labels, contrast, names, ...) on the page as it is now; the
 * violations as "rule: target" strings.
 */
export async function accessibilityProblems(page) {
  const source = readFileSync(require.resolve("axe-core/axe.min.js"), "utf8");
  await page.addScriptTag({ content: source });
  const result = await page.evaluate(async () => {
    // eslint-disable-next-line no-undef
    const r = await axe.run(document, { runOnly: { type: "tag", values: ["wcag2a", "wcag2aa", "wcag21aa"] } });
    return r.violations.map((v) => v.id + ": " + v.nodes.map((n) => n.target.join(" ")).join(", "));
  });
  return result;
}

/** Polls `fn` until it returns a truthy value or `timeoutMs` passes; resolves with the value. */
export async function waitFor(fn, timeoutMs, stepMs = 100) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn();
    if (v || Date.now() > end) return v;
    await new Promise((r) => setTimeout(r, stepMs));
  }
}
