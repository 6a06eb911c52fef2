// The dashboard in headless Chromium, driven by Playwright (playwright-core, with
// Debian's /usr/bin/chromium). Usage: node dashboard.mjs BASE_URL SCREENSHOT_PATH.
// Exits non-zero with a message on the first failed check.
import { chromium } from "playwright-core";

const [base, screenshot] = process.argv.slice(2);
const fail = (msg) => {
  console.error("FAIL: " + msg);
  process.exitCode = 1;
  throw new Error(msg);
};
const check = (cond, msg) => cond || fail(msg);

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const problems = [];
// Set while a step provokes an error on purpose: Chromium logs the 422 of the bad request.
let expected = null;
try {
  // An operator's laptop-sized window: what was cut off or unreadable at this size is checked.
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  page.on("console", (m) => {
    if (m.type() === "error" && !(expected && m.text().includes(expected))) problems.push("console: " + m.text());
  });
  page.on("pageerror", (e) => problems.push("page error: " + e.message));
  page.on("requestfailed", (r) => {
    // The stream the test stops on purpose ends as an aborted request.
    const stopped = r.url().includes("/stream?") && r.failure()?.errorText === "net::ERR_ABORTED";
    if (!stopped) problems.push("request failed: " + r.url() + " " + r.failure()?.errorText);
  });
  await page.goto(base + "/");
  await page.waitForFunction(() => document.getElementById("request").value.includes("kuka-iiwa7-r800"));

  // A bad request shows the problem+json, naming the field.
  const good = await page.inputValue("#request");
  const bad = JSON.parse(good);
  bad.duration = -1;
  await page.fill("#request", JSON.stringify(bad));
  expected = "status of 422";
  await page.click("#plan");
  await page.waitForSelector("#problem:not([hidden]) .field-error");
  expected = null;
  const pointer = await page.getAttribute("#problem .field-error", "data-pointer");
  check(pointer === "/duration", `the problem names /duration, not ${pointer}`);

  // A plan a robot cannot run (the KUKA circle in 1 s from rest, under the paper's law)
  // is shown as such: the summary leads with the verdict, not a healthy table.
  const fast = JSON.parse(good);
  fast.duration = 1;
  fast.timing = { law: "constant" };
  fast.solver = { algorithm: "dls" };
  await page.fill("#request", JSON.stringify(fast));
  await page.click("#plan");
  await page.waitForFunction(() => window.basplan.plan && window.basplan.plan.summary.executable === false);
  const verdict = await page.$eval("#summary tr.verdict", (tr) => ({ bad: tr.classList.contains("bad"), text: tr.textContent }));
  check(verdict.bad && verdict.text.includes("NOT EXECUTABLE"), `a plan that is not executable shows as such: ${JSON.stringify(verdict)}`);
  const fastId = await page.getAttribute("#plan-id", "data-id");
  await page.fill("#request", good);

  // The paper's KUKA case: plan, wait for the plots, compare with the JSON.
  await page.fill("#request", good);
  await page.click("#plan");
  await page.waitForSelector("#problem[hidden]", { state: "attached" });
  await page.waitForFunction((before) => {
    const shown = document.getElementById("plan-id").dataset.id;
    return shown && shown !== before && window.basplan.charts["chart-velocity"];
  }, fastId);
  const id = await page.getAttribute("#plan-id", "data-id");
  check(/^[0-9a-f]{32}$/.test(id), `a stored plan id, got ${id}`);
  const plan = await page.evaluate(async (id) => (await fetch(`/v1/plans/${id}`)).json(), id);
  const shown = await page.$$eval("#summary td[data-field]", (tds) =>
    Object.fromEntries(tds.map((td) => [td.dataset.field, td.dataset.value])));
  const s = plan.summary;
  const expect = {
    max_error: s.max_error, steady_max_error: s.steady_state.max_error, mean_error: s.mean_error,
    max_velocity_ratio: s.max_velocity_ratio, velocity_violations: s.velocity_violations,
    flagged_samples: s.flagged_samples, fk_evaluations: s.fk_evaluations, solve_ms: s.solve_ms,
    max_acceleration_ratio: s.max_acceleration_ratio, max_jerk_ratio: s.max_jerk_ratio,
    path_deviation: s.path_deviation, samples: plan.samples.length,
  };
  for (const [k, v] of Object.entries(expect)) {
    check(Number(shown[k]) === v, `summary ${k}: the page shows ${shown[k]}, the plan has ${v}`);
  }
  check(s.velocity_violations === 0, "no velocity violations");
  check(shown.executable === String(s.executable), `the page shows executable ${shown.executable}, the plan has ${s.executable}`);
  const lengths = await page.evaluate(() =>
    Object.fromEntries(Object.entries(window.basplan.charts).map(([k, c]) => [k, c.data[0].length])));
  for (const k of ["chart-error", "chart-joints", "chart-velocity", "chart-acceleration"]) {
    check(lengths[k] === plan.samples.length, `${k} plots ${lengths[k]} of ${plan.samples.length} samples`);
  }
  // The velocity plot's envelope is the plan's own limit in force.
  const env = await page.evaluate(() => window.basplan.charts["chart-velocity"].data[2]);
  check(env.every((v, k) => v === plan.samples[k].velocity_limit[0]), "the +limit envelope is the plan's");
  // The acceleration plot: the executable motion's accelerations inside ±the joint's limit.
  const acc = await page.evaluate(() => window.basplan.charts["chart-acceleration"].data);
  const aMax = plan.motion.max_accelerations[0];
  check(acc[1].every((a, k) => a === plan.samples[k].accelerations[0]), "the acceleration plot is the plan's");
  check(acc[2].every((a) => a === aMax) && acc[3].every((a) => a === -aMax), "the ±limit is the joint's acceleration limit");
  check(acc[1].every((a) => Math.abs(a) <= aMax), "accelerations inside the limit");
  // The error chart draws the band the samples were flagged against.
  const band = await page.evaluate(() => window.basplan.charts["chart-error"].data[2]);
  check(band.length === plan.samples.length && band.every((b) => b === s.error_band),
    `the error chart's band is the plan's ${s.error_band}`);
  // Every joint's charts are readable: the data spans at least a sixth of the velocity and
  // acceleration axes (a limit far off is left off scale and named in the legend), and the
  // position chart draws the joint's limits.
  const joints = plan.joint_names.length;
  for (let i = 0; i < joints; i++) {
    await page.selectOption("#velocity-joint", String(i));
    const view = await page.evaluate(() => {
      const c = window.basplan.charts;
      const reach = (id) => ({ max: c[id].scales.y.max,
        data: c[id].data[1].reduce((a, v) => Math.max(a, Math.abs(v)), 0) });
      return { v: reach("chart-velocity"), a: reach("chart-acceleration"), q: c["chart-position"].data };
    });
    for (const [what, r] of [["velocity", view.v], ["acceleration", view.a]]) {
      check(r.data >= r.max / 6, `joint ${i} ${what}: data reaches ${r.data} on an axis to ${r.max}`);
    }
    const [lo, hi] = [plan.motion.min_positions[i], plan.motion.max_positions[i]];
    check(view.q.length === 4 && view.q[2][0] === lo && view.q[3][0] === hi,
      `joint ${i}: the position chart draws its limits ${lo}, ${hi}`);
  }
  // The path canvases were drawn on.
  const inked = await page.evaluate(() => ["path-xy", "path-xz"].every((id) => {
    const c = document.getElementById(id);
    const px = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    for (let i = 3; i < px.length; i += 4) if (px[i] !== 0) return true;
    return false;
  }));
  check(inked, "the path projections are drawn");

  // The stored-plans list holds it, inside its panel: no column or button cut off.
  await page.click("#refresh");
  await page.waitForSelector(`#plans tr[data-id="${id}"]`);
  const fit = await page.evaluate((id) => {
    const panel = document.getElementById("editor-panel").getBoundingClientRect();
    const wrap = document.querySelector(".table-wrap");
    const button = document.querySelector(`#plans tr[data-id="${id}"] button`).getBoundingClientRect();
    return { overflow: wrap.scrollWidth - wrap.clientWidth, right: button.right, panel: panel.right };
  }, id);
  check(fit.overflow <= 0, `the stored-plans table overflows by ${fit.overflow} px`);
  check(fit.right <= fit.panel, `the Open button ends at ${fit.right}, past its panel at ${fit.panel}`);

  // Live: stream the stored plan and watch setpoints arrive, then plan-as-you-stream.
  await page.fill("#live-interval", "0.02");
  await page.click("#stream-stored");
  await page.waitForFunction(() => Number(document.getElementById("live-count").textContent) >= 25,
    null, { timeout: 20000 });
  const liveState = await page.textContent("#live-state");
  check(liveState === "streaming", `live state is '${liveState}'`);
  const lead = Number(await page.textContent("#live-lead-now"));
  check(Number.isFinite(lead), `buffer lead shown (${lead})`);
  await page.click("#stream-stop");
  await page.waitForFunction(() => document.getElementById("live-state").textContent === "stopped here");
  await page.fill("#live-interval", "0.2");
  await page.selectOption("#live-pace", "asap");
  await page.click("#stream-live");
  await page.waitForFunction(() => document.getElementById("live-state").textContent === "ended at rest",
    null, { timeout: 30000 }).catch(async () => fail("plan-as-you-stream did not end: state '" +
      (await page.textContent("#live-state")) + "', abort '" + (await page.textContent("#live-abort")) +
      "', problem '" + (await page.textContent("#problem")) + "'"));
  const count = Number(await page.textContent("#live-count"));
  const total = await page.evaluate(() => window.basplan.live.total);
  // One setpoint per sample, the stop's, and the final one at rest: all the header announced.
  check(count === total && count > plan.samples.length, `plan-as-you-stream delivered ${count} of ${total} setpoints`);
  check((await page.textContent("#live-late")) === "0", "no late setpoints");

  // A position-only plan has no orientation chart.
  check(await page.evaluate(() => document.getElementById("orientation-figure").hidden
    && !window.basplan.charts["chart-orientation"]), "no orientation chart without an orientation");

  // The tool's orientation held: its error is plotted beside the position error, against
  // the plan's own band, and the summary shows the orientation and limit figures.
  await page.selectOption("#preset", "pose");
  await page.click("#plan");
  await page.waitForFunction((id) => {
    const shown = document.getElementById("plan-id").dataset.id;
    return shown && shown !== id && window.basplan.charts["chart-orientation"];
  }, id);
  const posed = await page.evaluate(() => window.basplan.plan);
  const o = await page.evaluate(() => window.basplan.charts["chart-orientation"].data);
  check(o[0].length === posed.samples.length, `the orientation chart plots ${o[0].length} samples`);
  check(o[1].every((v, k) => v === (posed.samples[k].orientation_error > 0 ? posed.samples[k].orientation_error : null)),
    "the orientation chart plots the plan's orientation errors");
  check(o[2].every((b) => b === posed.summary.orientation.orientation_band), "the orientation band is the plan's");
  check(await page.isVisible("#chart-orientation"), "the orientation chart is visible");
  const posedShown = await page.$$eval("#summary td[data-field]", (tds) =>
    Object.fromEntries(tds.map((td) => [td.dataset.field, td.dataset.value])));
  for (const [k, v] of [["steady_max_orientation_error", posed.summary.orientation.steady_state_max_error],
    ["min_limit_margin", posed.summary.min_limit_margin], ["total_joint_travel", posed.summary.total_joint_travel]]) {
    check(Number(posedShown[k]) === v, `summary ${k}: the page shows ${posedShown[k]}, the plan has ${v}`);
  }
  await page.selectOption("#preset", "case2");
  await page.click("#plan");
  await page.waitForFunction(() => window.basplan.plan && !window.basplan.plan.summary.orientation);
  check(await page.evaluate(() => document.getElementById("orientation-figure").hidden), "the orientation chart goes with its plan");

  // Switching robots: a stream of the KUKA plan in progress, then a URDF SCARA with a
  // prismatic lift is planned. The live panel lets the KUKA stream go, and every caption
  // names the SCARA's units.
  await page.selectOption("#live-pace", "realtime");
  await page.fill("#live-interval", "0.02");
  await page.click("#stream-stored");
  await page.waitForFunction(() => Number(document.getElementById("live-count").textContent) >= 5,
    null, { timeout: 20000 });
  await page.selectOption("#preset", "scara");
  await page.click("#plan");
  await page.waitForFunction((id) => {
    const shown = document.getElementById("plan-id").dataset.id;
    return shown && shown !== id && window.basplan.plan.robot !== "kuka-iiwa7-r800";
  }, id);
  await page.waitForTimeout(500);
  const live = await page.evaluate(() => ({
    state: document.getElementById("live-state").textContent,
    count: document.getElementById("live-count").textContent,
    chart: Boolean(window.basplan.charts["chart-live"]),
  }));
  check(live.state === "idle" && live.count === "0" && !live.chart,
    `after switching robots the live panel shows ${JSON.stringify(live)}`);
  const scara = await page.evaluate(() => window.basplan.plan);
  const lift = scara.joint_units.indexOf("m");
  check(lift >= 0, `the SCARA has a prismatic joint (units ${scara.joint_units})`);
  const units = await page.textContent("#joints-unit");
  check(units.split(", ").sort().join() === "m,rad", `the joint chart's caption says '${units}'`);
  await page.selectOption("#velocity-joint", String(lift));
  const captions = await page.evaluate(() => ["position-unit", "velocity-unit", "acceleration-unit"]
    .map((id) => document.getElementById(id).textContent));
  check(captions.join() === "m,m/s,m/s²", `the lift's captions say ${captions}`);
  await page.screenshot({ path: screenshot, fullPage: true });
  check(problems.length === 0, "browser reported: " + JSON.stringify(problems));
  console.log(`ok: plan ${id}, ${plan.samples.length} samples, ${count} live setpoints; screenshot ${screenshot}`);
} finally {
  await browser.close();
}
