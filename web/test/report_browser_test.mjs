// The run report (docs/report.md) in a real browser: Debian's chromium, headless, driven by puppeteer-core.
//   node web/test/report_browser_test.mjs --cli build/bin/helitrack --source . --work DIR [--chromium PATH]
//        [--screenshot FILE.png]
// Flies two runs (the paper's helix with its gust, `run --report`; a short flight with sensing, then `report DIR`)
// and checks each page: no console error, no page error and no request beyond the file itself; the 3D canvas draws
// (its pixels are not uniform); moving the slider to t puts the vehicle, its attitude and the rotor disk where
// timeseries.csv says they are at t; every plot has its data and draws; the metrics and the resolved scenario are
// summary.json's. A missing chromium is a failure, never a skip.
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import path from "node:path";
import { pathToFileURL } from "node:url";
import puppeteer from "puppeteer-core";

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, "")] = process.argv[i + 1];
const cli = args.cli;
const source = args.source;
const work = args.work;
const chromium = args.chromium || process.env.HELITRACK_CHROMIUM || "/usr/bin/chromium";
const failures = [];
let checks = 0;
function check(ok, what) {
  ++checks;
  if (!ok) { failures.push(what); console.log(`FAIL ${what}`); }
}
function fatal(message) {
  console.log(`FAIL ${message}`);
  console.log("0 passed, 1 failed");
  process.exit(1);
}
if (!cli || !source || !work) fatal("usage: --cli PATH --source DIR --work DIR");
if (!fs.existsSync(chromium))
  fatal(`chromium not found at ${chromium}: install it with scripts/install-deps.sh (Debian's chromium package)`);

fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });
const run = (...a) => execFileSync(cli, a, { cwd: source, stdio: ["ignore", "pipe", "inherit"] }).toString();

// ---- the two result folders ----
const helix = path.join(work, "helix");
run("run", "config/paper_helix.yaml", "--out", helix, "--report", "--quiet");
const sensing = path.join(work, "sensing");
run("run", "config/paper_helix_rtk.yaml", "--out", sensing, "--set", "duration_s=12", "--quiet");
check(!fs.existsSync(path.join(sensing, "report.html")), "run without --report writes no report.html");
run("report", sensing, "--quiet");

function readCsv(file) {
  const lines = fs.readFileSync(file, "utf8").trim().split("\n");
  const header = lines[0].split(",");
  const columns = Object.fromEntries(header.map((h) => [h, []]));
  for (const line of lines.slice(1)) {
    const f = line.split(",");
    header.forEach((h, i) => columns[h].push(Number(f[i])));
  }
  return columns;
}
// timeseries.csv at time t, linearly between its rows (angles along the short way).
function csvAt(csv, name, t) {
  const ts = csv.t_s;
  let i = ts.findIndex((v) => v > t) - 1;
  if (i < 0) i = t <= ts[0] ? 0 : ts.length - 2;
  const f = Math.min(1, Math.max(0, (t - ts[i]) / (ts[i + 1] - ts[i])));
  const a = csv[name][i];
  let d = csv[name][i + 1] - a;
  if (/(phi|theta|psi)/.test(name)) d = Math.atan2(Math.sin(d), Math.cos(d));
  return a + d * f;
}
function bodyToNed(phi, theta, psi) {  // R = Rz(psi) Ry(theta) Rx(phi), docs/conventions.md
  const cf = Math.cos(phi), sf = Math.sin(phi), ct = Math.cos(theta), st = Math.sin(theta);
  const cp = Math.cos(psi), sp = Math.sin(psi);
  return [[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
    [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
    [-st, sf * ct, cf * ct]];
}
const apply = (M, v) => M.map((row) => row[0] * v[0] + row[1] * v[1] + row[2] * v[2]);
// The page's frame (docs/report.md): scene X = east, Y = up, Z = south. Inverse: north = -Z, east = X, down = -Y.
const nedOfScene = ([X, Y, Z]) => [-Z, X, -Y];

const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  // In a container chromium's sandbox cannot start; WebGL runs on SwiftShader (no GPU here).
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--window-size=1400,1000"],
});
const openTimes = {};

async function checkPage(name, dir, expect) {
  const file = path.join(dir, "report.html");
  check(fs.existsSync(file), `${name}: report.html written`);
  const bytes = fs.statSync(file).size;
  check(bytes <= 5 * 1024 * 1024, `${name}: report.html is ${bytes} bytes, at most 5 MiB`);
  const summary = JSON.parse(fs.readFileSync(path.join(dir, "summary.json"), "utf8"));
  const csv = readCsv(path.join(dir, "timeseries.csv"));
  const url = pathToFileURL(file).href;

  const page = await browser.newPage();
  await page.setViewport({ width: 1400, height: 1000 });
  const problems = [];
  page.on("console", (m) => { if (m.type() === "error") problems.push(`console error: ${m.text()}`); });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  page.on("requestfailed", (r) => problems.push(`request failed: ${r.url().slice(0, 80)}`));
  page.on("request", (r) => {
    const u = r.url();
    if (u !== url && !u.startsWith("data:") && !u.startsWith("blob:")) problems.push(`fetched ${u.slice(0, 100)}`);
  });
  const start = Date.now();
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.helitrackReport && window.helitrackReport.ready, { timeout: 20000 });
  openTimes[name] = Date.now() - start;
  check(problems.length === 0, `${name}: no console error, page error or fetch: ${problems.join("; ")}`);

  // The 3D canvas draws: copied to a 2D canvas, its pixels take many colours.
  const pixels = await page.evaluate(() => {
    const gl = document.querySelector("#scene canvas");
    const c = document.createElement("canvas");
    c.width = gl.width; c.height = gl.height;
    const g = c.getContext("2d");
    g.drawImage(gl, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    const colours = new Set();
    let sum = 0, sumSq = 0;
    for (let i = 0; i < d.length; i += 4) {
      colours.add((d[i] >> 3) << 10 | (d[i + 1] >> 3) << 5 | (d[i + 2] >> 3));
      const l = d[i] + d[i + 1] + d[i + 2];
      sum += l; sumSq += l * l;
    }
    const n = d.length / 4;
    return { colours: colours.size, sd: Math.sqrt(sumSq / n - (sum / n) ** 2), width: c.width };
  });
  check(pixels.width > 100 && pixels.colours >= 16 && pixels.sd > 2,
    `${name}: the 3D canvas is drawn (${pixels.colours} colours, luminance sd ${pixels.sd.toFixed(1)})`);

  // The slider: vehicle position, attitude and rotor disk at t against timeseries.csv.
  const tEnd = csv.t_s[csv.t_s.length - 1];
  for (const t of [0, 0.0123, 3.3333, tEnd * 0.41, tEnd * 0.77 + 0.0021, tEnd]) {
    const state = await page.evaluate((t) => {
      const slider = document.getElementById("time");
      slider.value = String(t);
      slider.dispatchEvent(new Event("input", { bubbles: true }));
      const r = window.helitrackReport;
      r.vehicle.updateWorldMatrix(true, true);
      const p = r.vehicle.getWorldPosition(new r.vehicle.position.constructor());
      const e = r.vehicle.matrixWorld.elements;  // column-major 4x4
      const m = [[e[0], e[4], e[8]], [e[1], e[5], e[9]], [e[2], e[6], e[10]]];
      r.rotor.updateWorldMatrix(true, false);
      const f = r.rotor.matrixWorld.elements;
      return { time: r.time(), label: document.getElementById("time-label").textContent, p: p.toArray(), m,
        normal: [f[4], f[5], f[6]], gust: r.gustArrow.visible };
    }, t);
    check(Math.abs(state.time - t) < 1e-9, `${name}: the slider sets t = ${t} (page says ${state.time})`);
    check(state.label.includes(t.toFixed(3)), `${name}: the time label shows ${t.toFixed(3)}: '${state.label}'`);
    const ned = nedOfScene(state.p);
    const want = ["x_m", "y_m", "z_m"].map((c) => csvAt(csv, c, t));
    const err = Math.hypot(ned[0] - want[0], ned[1] - want[1], ned[2] - want[2]);
    check(err < 2e-3, `${name}: vehicle at t = ${t} is at NED (${ned.map((v) => v.toFixed(4))}), ` +
      `timeseries.csv says (${want.map((v) => v.toFixed(4))}): off by ${err.toExponential(2)} m`);
    // Attitude: the scene's rotation is C R C^T with C the NED-to-scene map; compare R recovered from it.
    const R = bodyToNed(csvAt(csv, "phi_rad", t), csvAt(csv, "theta_rad", t), csvAt(csv, "psi_rad", t));
    const axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
    let attitudeErr = 0;
    for (const b of axes) {  // body axis b: NED direction R b, against the scene's image of the NED body axis
      const bodyScene = [b[1], -b[2], -b[0]];
      const seen = nedOfScene(apply(state.m, bodyScene));
      const expected = apply(R, b);
      attitudeErr = Math.max(attitudeErr, ...seen.map((v, k) => Math.abs(v - expected[k])));
    }
    check(attitudeErr < 2e-3, `${name}: attitude at t = ${t} as timeseries.csv's Euler angles (off by ${attitudeErr.toExponential(2)})`);
    // The rotor disk's normal: the main-rotor thrust direction (-sin a cos b, cos a sin b, -cos a cos b) in body axes.
    const a = csvAt(csv, "a_rad", t), b = csvAt(csv, "b_rad", t);
    const thrustNed = apply(R, [-Math.sin(a) * Math.cos(b), Math.cos(a) * Math.sin(b), -Math.cos(a) * Math.cos(b)]);
    const len = Math.hypot(...state.normal);
    const normalNed = nedOfScene(state.normal.map((v) => v / len));
    const diskErr = Math.max(...normalNed.map((v, k) => Math.abs(v - thrustNed[k])));
    check(diskErr < 2e-3, `${name}: rotor disk normal at t = ${t} is the thrust direction of a, b (off by ${diskErr.toExponential(2)})`);
    if (expect.gustOnset !== undefined) {
      check(state.gust === (t >= expect.gustOnset), `${name}: gust arrow ${state.gust ? "shown" : "hidden"} at t = ${t}`);
    }
  }

  // Every plot has its data and draws it.
  const plots = await page.evaluate(() => window.helitrackReport.plots.map((p) => {
    const u = p.uplot;
    const c = u.ctx.canvas;
    const d = u.ctx.getImageData(0, 0, c.width, c.height).data;
    // Pixels of the series' own colours (their strokes), not of the axes, grid or labels.
    const colours = u.series.slice(1).map((s) => [1, 3, 5].map((k) => parseInt(s.stroke().slice(k, k + 2), 16)));
    let inked = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i + 3] > 200 && colours.some((c) => Math.abs(d[i] - c[0]) < 40 && Math.abs(d[i + 1] - c[1]) < 40 &&
        Math.abs(d[i + 2] - c[2]) < 40)) ++inked;
    }
    return { id: p.id, labels: u.series.slice(1).map((s) => s.label), points: u.data[0].length,
      finite: u.data.slice(1).map((s) => s.filter((v) => Number.isFinite(v)).length), inked };
  }));
  const ids = plots.map((p) => p.id).join(",");
  check(ids === "x,y,z,vx,vy,vz,phi,theta,psi,pos_error,T_M,T_T,a,b", `${name}: the plots are ${ids}`);
  for (const p of plots) {
    check(p.points >= 100 && p.finite.every((k) => k >= 100), `${name}: plot ${p.id} has data (${p.points} points, finite ${p.finite})`);
    check(p.inked > 150, `${name}: plot ${p.id} draws its series (${p.inked} pixels of their colours)`);
    if (["x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi"].includes(p.id)) {
      check(p.labels.includes("estimate") === expect.estimate,
        `${name}: plot ${p.id} ${expect.estimate ? "has" : "has no"} estimate series (${p.labels})`);
      check(p.labels.includes("estimate - 1 sigma") === expect.estimate && p.labels.includes("estimate + 1 sigma") === expect.estimate,
        `${name}: plot ${p.id} ${expect.estimate ? "has" : "has no"} the estimate's sigma band (${p.labels})`);
    }
  }
  // An input plot's extremes survive the decimation: its data reach the CSV's minimum and maximum.
  const extremes = await page.evaluate(() => {
    const p = window.helitrackReport.plots.find((q) => q.id === "T_T").uplot;
    return [Math.min(...p.data[1]), Math.max(...p.data[1])];
  });
  check(Math.abs(extremes[0] - Math.min(...csv.T_T_N)) < 1e-4 && Math.abs(extremes[1] - Math.max(...csv.T_T_N)) < 1e-4,
    `${name}: T_T plot spans the CSV's [${Math.min(...csv.T_T_N)}, ${Math.max(...csv.T_T_N)}]: ${extremes}`);

  // Metrics and scenario: summary.json's.
  const shown = await page.evaluate(() => ({
    rows: [...document.querySelectorAll("#metrics tr")].map((r) => [...r.cells].map((c) => c.textContent)),
    scenario: document.getElementById("scenario").textContent,
  }));
  const rms = shown.rows.find((r) => r[0] === "metrics.rms_pos_error_m");
  check(rms && Math.abs(Number(rms[1]) - summary.metrics.rms_pos_error_m) <= 1e-5 * summary.metrics.rms_pos_error_m,
    `${name}: metrics table shows rms_pos_error_m = ${summary.metrics.rms_pos_error_m}: ${rms}`);
  check(shown.rows.length > 20, `${name}: metrics table has ${shown.rows.length} rows`);
  check(JSON.stringify(JSON.parse(shown.scenario)) === JSON.stringify(summary.scenario),
    `${name}: the scenario shown is summary.json's resolved scenario`);

  // Play advances the replay; pause stops it.
  await page.evaluate(() => window.helitrackReport.setTime(0));
  await page.click("#play");
  await new Promise((r) => setTimeout(r, 400));
  await page.click("#play");
  const played = await page.evaluate(() => window.helitrackReport.time());
  check(played > 0.1 && played < 2, `${name}: play advanced the replay to ${played} s in 0.4 s`);
  check(problems.length === 0, `${name}: still no console error after the interaction: ${problems.join("; ")}`);

  if (args.screenshot && expect.screenshot) {
    await page.evaluate(() => window.helitrackReport.setTime(17.5));
    await page.screenshot({ path: args.screenshot, fullPage: true });
  }
  await page.close();
}

try {
  await checkPage("paper_helix", helix, { estimate: false, gustOnset: 15, screenshot: true });
  await checkPage("sensing", sensing, { estimate: true });
} finally {
  await browser.close();
}
console.log(`open time (goto to ready): ${Object.entries(openTimes).map(([k, v]) => `${k} ${v} ms`).join(", ")}`);
for (const [name, ms] of Object.entries(openTimes)) check(ms < 15000, `${name}: opens in ${ms} ms (< 15000; a regression guard, the load of a shared machine varies)`);
console.log(`${checks - failures.length} passed, ${failures.length} failed`);
process.exit(failures.length ? 1 : 0);
