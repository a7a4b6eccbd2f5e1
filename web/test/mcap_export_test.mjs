// `helitrack export DIR --format mcap` (docs/report.md) read back by an independent reader, @mcap/core's
// McapStreamReader: every record parses and the file ends with its footer and magic; the schemas, channels and
// message counts are the ones documented; every message is JSON of its schema's fields; the vehicle's pose and the
// transforms are timeseries.csv's rows; a folder that is not a run exits 2.
//   node web/test/mcap_export_test.mjs --cli build/bin/helitrack --source . --work DIR
import { execFileSync, spawnSync } from "node:child_process";
import fs from "node:fs";
import path from "node:path";
import { McapStreamReader } from "@mcap/core";

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, "")] = process.argv[i + 1];
const { cli, source, work } = args;
const failures = [];
let checks = 0;
function check(ok, what) {
  ++checks;
  if (!ok) { failures.push(what); console.log(`FAIL ${what}`); }
}
fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });
const run = path.join(work, "run");
execFileSync(cli, ["run", "config/paper_helix.yaml", "--out", run, "--set", "duration_s=5", "--quiet"], { cwd: source });
const out = execFileSync(cli, ["export", run, "--format", "mcap"], { cwd: source }).toString();
const file = path.join(run, "flight.mcap");
check(out === `export: ${file}\n`, `export prints the file: '${out}'`);

// timeseries.csv
const lines = fs.readFileSync(path.join(run, "timeseries.csv"), "utf8").trim().split("\n");
const header = lines[0].split(",");
const rows = lines.slice(1).map((l) => Object.fromEntries(l.split(",").map((v, i) => [header[i], v])));

const reader = new McapStreamReader({ validateCrcs: true });
reader.append(new Uint8Array(fs.readFileSync(file)));
const schemas = new Map();
const channels = new Map();
const messages = new Map();
let headerRecord = null;
let footer = false;
for (let record; (record = reader.nextRecord());) {
  if (record.type === "Header") headerRecord = record;
  if (record.type === "Schema") schemas.set(record.id, record);
  if (record.type === "Channel") channels.set(record.id, record);
  if (record.type === "Message") {
    if (!messages.has(record.channelId)) messages.set(record.channelId, []);
    messages.get(record.channelId).push(record);
  }
  if (record.type === "Footer") footer = true;
}
check(reader.done(), "the reader reached the closing magic");
check(footer, "a Footer record");
check(headerRecord && headerRecord.library.startsWith("helitrack "), `header library: ${headerRecord && headerRecord.library}`);

const schemaNames = [...schemas.values()].map((s) => s.name).sort();
check(JSON.stringify(schemaNames) === JSON.stringify(["foxglove.FrameTransform", "foxglove.PoseInFrame",
  "foxglove.SceneUpdate", "helitrack.TimeseriesRow"]), `schemas: ${schemaNames}`);
for (const s of schemas.values()) {
  check(s.encoding === "jsonschema", `schema ${s.name} encoding ${s.encoding}`);
  let parsed = null;
  try { parsed = JSON.parse(new TextDecoder().decode(s.data)); } catch { /* checked below */ }
  check(parsed && parsed.type === "object" && parsed.properties, `schema ${s.name} is a JSON Schema object`);
}
const byTopic = Object.fromEntries([...channels.values()].map((c) => [c.topic, c]));
check(JSON.stringify(Object.keys(byTopic).sort()) ===
  JSON.stringify(["/paths", "/reference/pose", "/tf", "/timeseries", "/vehicle/pose"]), `topics: ${Object.keys(byTopic)}`);
const expectSchema = { "/tf": "foxglove.FrameTransform", "/vehicle/pose": "foxglove.PoseInFrame",
  "/reference/pose": "foxglove.PoseInFrame", "/paths": "foxglove.SceneUpdate", "/timeseries": "helitrack.TimeseriesRow" };
const expectCount = { "/tf": rows.length + 1, "/vehicle/pose": rows.length, "/reference/pose": rows.length,
  "/paths": 1, "/timeseries": rows.length };
const decoded = {};
for (const [topic, c] of Object.entries(byTopic)) {
  check(c.messageEncoding === "json", `${topic} encoding ${c.messageEncoding}`);
  check(schemas.get(c.schemaId) && schemas.get(c.schemaId).name === expectSchema[topic], `${topic} schema`);
  const list = messages.get(c.id) || [];
  check(list.length === expectCount[topic], `${topic}: ${list.length} messages, expected ${expectCount[topic]}`);
  let increasing = true;
  for (let i = 1; i < list.length; ++i) if (list[i].logTime < list[i - 1].logTime) increasing = false;
  check(increasing, `${topic}: log times do not decrease`);
  decoded[topic] = list.map((m) => ({ logTime: m.logTime, json: JSON.parse(new TextDecoder().decode(m.data)) }));
}

// The rows: pose position, transform, timestamps and the timeseries values against timeseries.csv.
const q2R = ({ x, y, z, w }) => [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]];
function bodyToNed(phi, theta, psi) {
  const cf = Math.cos(phi), sf = Math.sin(phi), ct = Math.cos(theta), st = Math.sin(theta);
  const cp = Math.cos(psi), sp = Math.sin(psi);
  return [[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
    [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp], [-st, sf * ct, cf * ct]];
}
let worstPosition = 0, worstRotation = 0, worstTime = 0, worstValue = 0;
for (let i = 0; i < rows.length; ++i) {
  const r = rows[i];
  const pose = decoded["/vehicle/pose"][i];
  const tf = decoded["/tf"][i + 1].json;
  const p = pose.json.pose.position;
  worstPosition = Math.max(worstPosition, Math.abs(p.x - r.x_m), Math.abs(p.y - r.y_m), Math.abs(p.z - r.z_m),
    Math.abs(tf.translation.x - r.x_m));
  const R = bodyToNed(Number(r.phi_rad), Number(r.theta_rad), Number(r.psi_rad));
  const Q = q2R(tf.rotation);
  for (let a = 0; a < 3; ++a) for (let b = 0; b < 3; ++b) worstRotation = Math.max(worstRotation, Math.abs(Q[a][b] - R[a][b]));
  worstTime = Math.max(worstTime, Math.abs(Number(pose.logTime) / 1e9 - Number(r.t_s)),
    Math.abs(pose.json.timestamp.sec + pose.json.timestamp.nsec / 1e9 - Number(r.t_s)));
  const row = decoded["/timeseries"][i].json;
  for (const name of ["t_s", "x_m", "T_M_N", "a_rad", "pos_error_m", "wind_x_mps"]) {
    worstValue = Math.max(worstValue, Math.abs(row[name] - Number(r[name])));
  }
  if (i === 0) check(tf.parent_frame_id === "ned" && tf.child_frame_id === "base_link", "tf ned -> base_link");
}
check(worstPosition < 1e-9, `poses are timeseries.csv's positions (worst ${worstPosition})`);
check(worstRotation < 1e-9, `transforms' rotations are timeseries.csv's Euler angles (worst ${worstRotation})`);
check(worstTime < 1e-9, `log times and stamps are t_s (worst ${worstTime})`);
check(worstValue < 1e-9, `/timeseries rows are timeseries.csv's values (worst ${worstValue})`);
const world = decoded["/tf"][0].json;
check(world.parent_frame_id === "world" && world.child_frame_id === "ned", "the fixed world -> ned transform first");
// world is x east, y north, z up: NED's down axis (0, 0, 1) is world's (0, 0, -1), north is world's y.
const W = q2R(world.rotation);
check(Math.abs(W[2][2] + 1) < 1e-12 && Math.abs(W[1][0] - 1) < 1e-12 && Math.abs(W[0][1] - 1) < 1e-12,
  `world -> ned maps down to -up and north to y: ${JSON.stringify(W)}`);
const scene = decoded["/paths"][0].json;
const strips = scene.entities[0].lines;
check(strips.length === 2 && strips.every((l) => l.points.length > 100), "two path line strips with points");
const last = rows[rows.length - 1];
const flownEnd = strips[1].points[strips[1].points.length - 1];
check(Math.abs(flownEnd.z - Number(last.z_m)) < 1e-9, "the flown path ends at the last row");

// Bad input: not a run result, an unknown format; neither writes anything.
const bad = spawnSync(cli, ["export", path.join(source, "config"), "--format", "mcap"], { encoding: "utf8" });
check(bad.status === 2 && bad.stderr.includes("config") && bad.stderr.trim().split("\n").length === 1,
  `export of a non-result exits 2 naming it: ${bad.status} ${bad.stderr}`);
check(!fs.existsSync(path.join(source, "config", "flight.mcap")), "nothing written into config/");
const ulog = spawnSync(cli, ["export", run, "--format", "ulog"], { encoding: "utf8" });
check(ulog.status === 2, `an unknown format exits 2: ${ulog.status} ${ulog.stderr.trim()}`);
// A flight.mcap helitrack did not write is kept.
fs.writeFileSync(file, "not mine");
const keep = spawnSync(cli, ["export", run, "--format", "mcap"], { encoding: "utf8" });
check(keep.status === 2 && fs.readFileSync(file, "utf8") === "not mine", `a foreign flight.mcap is kept: ${keep.stderr.trim()}`);

console.log(`${checks - failures.length} passed, ${failures.length} failed`);
process.exit(failures.length ? 1 : 0);
