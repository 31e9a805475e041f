// The explorer in a real browser: Debian's Chromium driven by playwright-core (never a
// downloaded browser). Starts `skidpad serve --port 0`, then: loads the page, moves the speed
// slider with the keyboard and checks the diagram's fold labels against `skidpad continue` at
// that speed, clicks the portrait and checks a trajectory is drawn, runs step steers open loop
// and with MCS and checks the status against `skidpad simulate`, uploads a bad car file and
// checks the message against the command line's, reopens the shared URL. Measures the
// slider-to-redraw latency (reported, not asserted: machines differ) and writes screenshots and
// the measurements into target/browser/.
//
// Usage: node explorer.test.mjs [path/to/skidpad]   (default ../../target/release/skidpad)
import { chromium } from "playwright-core";
import { spawn, execFileSync } from "node:child_process";
import { mkdirSync, writeFileSync } from "node:fs";
import { loadavg, cpus } from "node:os";
import { dirname, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import assert from "node:assert/strict";

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, "../..");
const bin = resolve(process.argv[2] || process.env.SKIDPAD_BIN || resolve(root, "target/release/skidpad"));
const out = resolve(root, "target/browser");
mkdirSync(out, { recursive: true });

const cli = (args) => JSON.parse(execFileSync(bin, args, { encoding: "utf8", stdio: ["ignore", "pipe", "ignore"] }));

function startServer() {
  return new Promise((ok, fail) => {
    const t0 = performance.now();
    const p = spawn(bin, ["serve", "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
    let buf = "";
    p.stdout.on("data", (d) => {
      buf += d;
      const m = buf.match(/skidpad explorer: (http:\/\/\S+)/);
      if (m) ok({ proc: p, url: m[1], startMs: performance.now() - t0 });
    });
    p.on("exit", (c) => fail(new Error(`skidpad serve exited with ${c}`)));
    setTimeout(() => fail(new Error("skidpad serve printed no address in 10 s")), 10000);
  });
}

const results = [];
async function check(name, fn) {
  const t0 = performance.now();
  try {
    await fn();
    results.push({ name, ok: true });
    console.log(`ok   ${name} (${(performance.now() - t0).toFixed(0)} ms)`);
  } catch (e) {
    results.push({ name, ok: false, error: String(e && e.stack || e) });
    console.log(`FAIL ${name}\n${e && e.stack || e}`);
  }
}

const server = await startServer();
console.log(`server at ${server.url}, up in ${server.startMs.toFixed(0)} ms (spawn to printed address)`);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const page = await browser.newPage({ viewport: { width: 1400, height: 1900 } });
const consoleErrors = [];
page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
page.on("pageerror", (e) => consoleErrors.push(String(e)));
const measures = { server_start_ms: server.startMs, browser: browser.version(), cpus: cpus().length, load_average_before: loadavg() };

const ready = (what, n) => page.waitForFunction(([w, k]) => (window.explorer.ready[w] || 0) >= k, [what, n], { timeout: 30000 });

await check("page loads and draws every view", async () => {
  const t0 = performance.now();
  await page.goto(server.url);
  await page.waitForFunction(() => window.explorer && window.explorer.ready.init && window.explorer.ready.views >= 1, null, { timeout: 30000 }).catch(async () => {
    throw new Error(`no first draw: ${await page.evaluate(() => JSON.stringify({ r: window.explorer && window.explorer.ready, err: document.querySelector("#car-error").textContent, res: performance.getEntriesByType("resource").map((e) => [e.name, Math.round(e.startTime), Math.round(e.duration), e.responseStatus]) }))}`);
  });
  measures.first_draw_ms = performance.now() - t0;
  assert.equal(await page.locator("#diagram-beta .sp-label").count(), 2);
  assert.ok((await page.locator("#map-speed path").count()) >= 2);
});

await check("speed slider: fold labels equal `skidpad continue` at the new speed", async () => {
  const slider = page.locator("#s-speed");
  await slider.focus();
  const lat = [];
  // Ten key presses of 0.5 m/s: 20 → 25 m/s, each waited for and timed in the page.
  for (let k = 0; k < 10; k++) {
    const before = await page.evaluate(() => window.explorer.latency.length);
    await page.keyboard.press("ArrowRight");
    await page.waitForFunction((b) => window.explorer.latency.length > b, before, { timeout: 30000 }).catch(async (e) => {
      throw new Error(`key press ${k}: no redraw; page state ${await page.evaluate(() => JSON.stringify({ s: window.explorer.state.speed, l: window.explorer.latency, r: window.explorer.ready, f: document.activeElement.id, p: window.explorer.pending, res: performance.getEntriesByType("resource").slice(-12).map((e) => [e.name, Math.round(e.startTime), Math.round(e.duration), e.responseStatus]) }))}`);
    });
    lat.push(await page.evaluate(() => window.explorer.latency[window.explorer.latency.length - 1].ms));
  }
  assert.equal(await page.evaluate(() => window.explorer.state.speed), 25);
  const labels = await page.locator("#diagram-beta .sp-label").evaluateAll((els) => els.map((e) => ({ label: e.dataset.label, param: Number(e.dataset.param), text: e.textContent })));
  const ref = cli(["continue", "--road", "lfr", "--speed", "25", "--json"]).special_points.filter((p) => p.label === "LP").map((p) => p.param).sort((a, b) => a - b);
  const got = labels.filter((l) => l.label === "LP").map((l) => l.param).sort((a, b) => a - b);
  assert.deepEqual(got, ref, "fold δ on the page vs skidpad continue --speed 25");
  for (const l of labels) {
    const shown = Number(l.text.split("=")[1]);
    assert.ok(Math.abs(shown - l.param) <= 5e-6 * Math.abs(l.param), `label ${l.text} vs ${l.param}`);
  }
  // The fold moved: at 20 m/s it is at ±0.015841341802151 rad.
  assert.ok(Math.abs(Math.abs(got[1]) - 0.015841341802151) > 1e-4);
  lat.sort((a, b) => a - b);
  measures.slider_to_redraw_ms = { samples: lat, median: lat[Math.floor(lat.length / 2)], max: lat[lat.length - 1] };
});

await check("portrait: a click releases the car and its trajectory is drawn", async () => {
  await ready("portrait", 1);
  measures.portrait = await page.evaluate(() => window.explorer.portraitTimes);
  const box = await page.locator("#portrait").boundingBox();
  // A point right of the centre of the plot area: β ≈ 0.1, r ≈ 0.15.
  await page.mouse.click(box.x + box.width * 0.62, box.y + box.height * 0.40);
  await page.waitForFunction(() => {
    const p = document.querySelector("#trajectory");
    return p && Number(p.dataset.points) > 10;
  }, null, { timeout: 30000 });
  const status = await page.locator("#trajectory-status").textContent();
  assert.match(status, /released at β = /);
  await page.waitForTimeout(3000); // let the animation run to its end for the screenshot
});

const runManoeuvre = async (controller) => {
  await page.selectOption("#m-kind", "step");
  await page.fill("#m-amp", String(0.03 * 180 / Math.PI));
  await page.fill("#m-tend", "7");
  await page.selectOption("#m-controller", controller);
  await page.evaluate(() => { delete document.querySelector("#m-status").dataset.status; });
  await page.click("#m-run");
  await page.waitForFunction(() => document.querySelector("#m-status").dataset.status, null, { timeout: 30000 });
  return { status: await page.locator("#m-status").getAttribute("data-status"), text: await page.locator("#m-status").textContent() };
};

await check("manoeuvre: step steer open loop spins, MCS holds it, as `skidpad simulate` says", async () => {
  for (const c of ["none", "mcs"]) {
    const got = await runManoeuvre(c);
    // The page steps at 0.5 s (so its plots show the car before the step).
    const ref = cli(["simulate", "--road", "lfr", "--speed", "25", "--steer", "step:0.03@0.5", "--t-end", "7", "--controller", c, "--json"]);
    assert.equal(got.status, ref.status, `${c}: ${got.text}`);
    if (ref.status === "spun") assert.match(got.text, new RegExp(`SPUN .* t = ${ref.spin_time.toFixed(2)} s`));
    else assert.match(got.text, /completed 7 s without spinning/);
  }
  assert.equal(await page.locator("#m-path polygon, #m-path path").count() > 5, true);
});

await check("shared URL reopens the same state", async () => {
  const url = page.url();
  const p2 = await browser.newPage();
  await p2.goto(url);
  await p2.waitForFunction(() => window.explorer && window.explorer.ready.views >= 1, null, { timeout: 30000 });
  assert.equal(await p2.evaluate(() => window.explorer.state.speed), 25);
  assert.equal(await p2.locator("#m-controller").inputValue(), "mcs");
  await p2.close();
});

await page.screenshot({ path: resolve(out, "explorer.png"), fullPage: true });

await check("a bad car file gets the command line's message", async () => {
  const text = (await import("node:fs")).readFileSync(resolve(root, "examples/vehicles/paper-lfr.toml"), "utf8").replace("mass = 1500.0", "mass = -5.0");
  await page.setInputFiles("#upload", { name: "bad.toml", mimeType: "text/plain", buffer: Buffer.from(text) });
  await page.waitForFunction(() => document.querySelector("#car-error").textContent.length > 0, null, { timeout: 30000 });
  const shown = await page.locator("#car-error").textContent();
  const tmp = resolve(out, "bad.toml");
  writeFileSync(tmp, text);
  let cliMsg = "";
  try {
    execFileSync(bin, ["continue", "--vehicle", tmp], { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] });
  } catch (e) {
    assert.equal(e.status, 2);
    cliMsg = e.stderr;
  }
  // The same words after the file's name: "vehicle.mass = -5 …".
  const tail = (s, name) => s.slice(s.indexOf(name) + name.length).trim().replace(/^:\s*/, "");
  assert.ok(shown.startsWith("bad.toml: "), shown);
  assert.equal(tail(shown, "uploaded car file").split("\n")[0].trim(), tail(cliMsg, tmp).trim().split("\n")[0], `${shown} vs ${cliMsg}`);
  await page.screenshot({ path: resolve(out, "explorer-bad-file.png") });
});

await check("API round trip from the page (the LFR diagram, 40 calls)", async () => {
  const r = await page.evaluate(async () => {
    const rt = [], srv = [];
    for (let k = 0; k < 40; k++) {
      const t0 = performance.now();
      const resp = await fetch("/api/diagram", { method: "POST", body: JSON.stringify({ car: { road: "lfr" } }) });
      const doc = await resp.json();
      rt.push(performance.now() - t0);
      srv.push(doc.elapsed_s * 1e3);
    }
    const med = (a) => a.slice().sort((x, y) => x - y)[a.length >> 1];
    return { round_trip_ms: med(rt.slice(5)), server_ms: med(srv.slice(5)) };
  });
  assert.ok(r.round_trip_ms > 0 && r.server_ms > 0);
  measures.diagram_api = r;
});

await check("no errors on the console", async () => {
  assert.deepEqual(consoleErrors.filter((e) => !/status of (409|422)/.test(e)), []);
});

await browser.close();
server.proc.kill();
measures.load_average_after = loadavg();
writeFileSync(resolve(out, "measurements.json"), JSON.stringify(measures, null, 1) + "\n");
console.log("measurements:", JSON.stringify(measures));
const failed = results.filter((r) => !r.ok);
console.log(`${results.length - failed.length} passed, ${failed.length} failed; screenshots in ${out}`);
process.exit(failed.length ? 1 : 0);
