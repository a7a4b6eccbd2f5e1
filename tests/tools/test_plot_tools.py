#!/usr/bin/python3
"""The figure tools of tools/ run on small result folders made by the helitrack program.

Usage (ctest runs it): /usr/bin/python3 tests/tools/test_plot_tools.py PATH/TO/helitrack
   or: /usr/bin/python3 -m pytest tests/tools -q   (the CLI from HELITRACK_CLI, else build/bin/helitrack)
Each tool must write its figures (PNG and PDF) from a real result folder, and end with one line naming the problem
and a non-zero exit status, never a Python traceback, on a folder that is missing, empty or malformed. The figures'
layout is checked on the figure objects the tools build (imported from tools/): the 3D plot's z label inside the
saved crop, labelled ticks on the log axes, one scatter panel per scaled factor, the estimation panels scaled to the
steady part with the gust spike clipped.
"""
import importlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

SOURCE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOLS = os.path.join(SOURCE_DIR, "tools")
PYTHON = "/usr/bin/python3"
# argv[1] when run as a script (ctest); under pytest, HELITRACK_CLI or the default build's.
CLI = os.environ.get("HELITRACK_CLI", os.path.join(SOURCE_DIR, "build", "bin", "helitrack"))
SCENARIO = os.path.join(SOURCE_DIR, "config", "paper_helix.yaml")
SENSING_SCENARIO = os.path.join(SOURCE_DIR, "config", "paper_helix_rtk.yaml")
CONTROLLERS = [os.path.join(SOURCE_DIR, "config", "controllers", name)
               for name in ("mpc_backstepping_paper.yaml", "cascaded_pid.yaml")]
# 3 s flights with the gust at 1 s: every figure has a gust to mark, and little to draw.
SHORT = ["--set", "duration_s=3", "--set", "wind.gust.onset_s=1"]


def run(args, **kwargs):
    return subprocess.run(args, capture_output=True, text=True, timeout=300, **kwargs)


def tool_module(name):
    """A tool of tools/ imported, to inspect the figures it builds (it selects the Agg backend itself)."""
    if TOOLS not in sys.path:
        sys.path.insert(0, TOOLS)
    return importlib.import_module(name)


def labelled_ticks(axis):
    """The major tick labels an axis shows: inside its view and with text (draw the figure first)."""
    lo, hi = sorted(axis.get_view_interval())
    return [label.get_text() for loc, label in zip(axis.get_majorticklocs(), axis.get_majorticklabels())
            if lo <= loc <= hi and label.get_text()]


class PlotTools(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="helitrack_plot_tools_")
        cls.run_dir = os.path.join(cls.work, "run")
        cls.compare_dir = os.path.join(cls.work, "compare")
        cls.robustness_dir = os.path.join(cls.work, "robustness")
        cls.sensing_dir = os.path.join(cls.work, "sensing")
        # Two scaled settings, the inertia one of three elements, and a drawn gust azimuth: five columns for the
        # scatter.
        for args in ([CLI, "run", SCENARIO, "--quiet", "--out", cls.run_dir] + SHORT,
                     [CLI, "compare", SCENARIO, "--controllers"] + CONTROLLERS + ["--out", cls.compare_dir] + SHORT,
                     [CLI, "robustness", SCENARIO, "--scale", "vehicle.mass_kg=0.9:1.1",
                      "--scale", "vehicle.inertia_diag_kgm2=0.8:1.2",
                      "--draw", "wind.gust.azimuth_rad=0:6.283185307179586", "--samples", "3",
                      "--out", cls.robustness_dir] + SHORT,
                     [CLI, "run", SENSING_SCENARIO, "--quiet", "--out", cls.sensing_dir] + SHORT):
            r = run(args)
            if r.returncode != 0:
                raise RuntimeError(f"{' '.join(args)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.work, ignore_errors=True)

    def tool(self, name, folder):
        return run([PYTHON, os.path.join(TOOLS, name), folder])

    def expect_figures(self, name, folder, figures):
        r = self.tool(name, folder)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for figure in figures:
            for ext in ("png", "pdf"):
                path = os.path.join(folder, f"{figure}.{ext}")
                self.assertTrue(os.path.isfile(path) and os.path.getsize(path) > 1000, path)
        leftovers = [f for f in os.listdir(folder) if f.startswith(".") and ".tmp." in f]
        self.assertEqual(leftovers, [], "temporary figure files left behind")

    def expect_clear_error(self, name, folder, mentions):
        r = self.tool(name, folder)
        self.assertNotEqual(r.returncode, 0, f"{name} accepted {folder}:\n{r.stdout}{r.stderr}")
        self.assertNotIn("Traceback", r.stderr, r.stderr)
        lines = [line for line in r.stderr.splitlines() if line.strip()]
        self.assertEqual(len(lines), 1, f"expected one line, got:\n{r.stderr}")
        self.assertIn(name, lines[0])
        self.assertIn(mentions, lines[0])

    def copy(self, source, name):
        target = os.path.join(self.work, name)
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(source, target)
        return target

    def test_plot_run_writes_the_papers_figures(self):
        self.expect_figures("plot_run.py", self.copy(self.run_dir, "run_ok"),
                            ["fig2_trajectory_3d", "fig3_position", "fig4_attitude", "fig5_attitude_error",
                             "fig6_inputs"])

    def test_plot_run_keeps_the_z_label_of_the_3d_figure(self):
        # matplotlib's Axes3D leaves its axis labels out of the tight bounding box: the crop of bbox_inches="tight"
        # cut the z label off. The crop save() uses must hold the label, and the PNG must be that crop.
        plot_run = tool_module("plot_run")
        d = plot_run.load_timeseries(os.path.join(self.run_dir, "timeseries.csv"))
        fig = plot_run.trajectory_3d_figure(d, 1.0, "test")
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        crop = fig.get_tightbbox(renderer, bbox_extra_artists=plot_run.tight_artists(fig))  # inches
        label = fig.axes[0].zaxis.label.get_window_extent(renderer).transformed(fig.dpi_scale_trans.inverted())
        self.assertEqual(fig.axes[0].zaxis.label.get_text(), "altitude -z [m]")
        for inside in (crop.x0 <= label.x0, label.x1 <= crop.x1, crop.y0 <= label.y0, label.y1 <= crop.y1):
            self.assertTrue(inside, f"z label {label} outside the crop {crop}")
        folder = os.path.join(self.work, "run_3d")
        os.makedirs(folder, exist_ok=True)
        plot_run.save(fig, folder, "fig2")
        height, width = plt_image_size(os.path.join(folder, "fig2.png"))
        pad = plot_run.plt.rcParams["savefig.pad_inches"]
        # Within 1.5 %: text is laid out again at the saved dpi; the label's width alone is 3 % of the figure.
        self.assertAlmostEqual(width / ((crop.width + 2 * pad) * 130), 1.0, delta=0.015)
        self.assertAlmostEqual(height / ((crop.height + 2 * pad) * 130), 1.0, delta=0.015)

    def test_plot_compare_writes_the_overlays(self):
        self.expect_figures("plot_compare.py", self.copy(self.compare_dir, "compare_ok"),
                            ["compare_position_error", "compare_inputs", "compare_tilt"])

    def test_plot_robustness_writes_the_distributions(self):
        self.expect_figures("plot_robustness.py", self.copy(self.robustness_dir, "robustness_ok"),
                            ["robustness_cdf", "robustness_scatter"])

    def test_plot_robustness_labels_its_log_axes(self):
        # LogLocator labels whole decades only: errors within one decade showed one tick label. At least three now,
        # inside the data's range, on the study's CDF and on hand-made ranges (narrow, one decade, four decades).
        plot_robustness = tool_module("plot_robustness")
        _, rows, _ = plot_robustness.load(self.robustness_dir)
        metrics = plot_robustness.drawn_metrics(rows)
        fig = plot_robustness.cdf_figure(rows, metrics, "test")
        fig.canvas.draw()
        self.assertEqual(len(fig.axes), 2)
        for ax in fig.axes:
            labels = labelled_ticks(ax.xaxis)
            self.assertGreaterEqual(len(labels), 3, f"{ax.get_xlabel()}: {labels}")
            self.assertEqual(len(set(labels)), len(labels), labels)
        plot_robustness.plt.close(fig)
        for values in ([1.21e-3, 1.24e-3, 1.33e-3], [1.2e-3, 3.5e-3], [2e-4, 0.5, 3.0], [0.0125]):
            fig, ax = plot_robustness.plt.subplots()
            ax.plot(values, [1] * len(values))
            ax.set_xscale("log")
            plot_robustness.log_ticks(ax.xaxis, values)
            fig.canvas.draw()
            labels = labelled_ticks(ax.xaxis)
            self.assertGreaterEqual(len(labels), 3, f"{values}: {labels}")
            self.assertEqual(len(set(labels)), len(labels), labels)
            lo, hi = ax.get_xlim()
            self.assertTrue(lo <= min(values) and max(values) <= hi, (lo, hi))
            plot_robustness.plt.close(fig)

    def test_paired_studies_of_a_study_with_itself_are_equal(self):
        # tools/paired_studies.py (docs/robustness.md): a study against itself has the same figures on both sides
        # and every ratio 1.00; studies of other sizes are refused.
        r = run([PYTHON, os.path.join(TOOLS, "paired_studies.py"), self.robustness_dir, self.robustness_dir])
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        rows = [line for line in r.stdout.splitlines() if line.startswith("| ") and not line.startswith("| controller")]
        self.assertEqual(len(rows), 1, r.stdout)
        cells = [c.strip() for c in rows[0].strip("|").split("|")]
        self.assertEqual(cells[1], cells[2])
        self.assertEqual(cells[3], cells[4])
        self.assertEqual(cells[5], "1.00 / 1.00 / 1.00 / 1.00")
        r = run([PYTHON, os.path.join(TOOLS, "paired_studies.py"), self.robustness_dir, self.compare_dir])
        self.assertNotEqual(r.returncode, 0)

    def test_plot_robustness_scatters_every_scaled_factor(self):
        # One row of panels per scaled factor (a column per metric), not the first factor only.
        plot_robustness = tool_module("plot_robustness")
        _, rows, factors = plot_robustness.load(self.robustness_dir)
        self.assertEqual(factors, ["vehicle.mass_kg_factor"] + [f"vehicle.inertia_diag_kgm2[{i}]_factor"
                                                               for i in range(3)] + ["wind.gust.azimuth_rad_drawn"])
        metrics = plot_robustness.drawn_metrics(rows)
        fig = plot_robustness.scatter_figure(rows, metrics, factors, "test")
        fig.canvas.draw()
        self.assertEqual(len(fig.axes), len(factors) * len(metrics))
        grid = fig.axes[0].get_subplotspec().get_gridspec()
        self.assertEqual((grid.nrows, grid.ncols), (len(factors), len(metrics)))
        for ax in fig.axes:
            self.assertEqual(len(ax.collections[0].get_offsets()), 3)  # every sample of the controller
            self.assertGreaterEqual(len(labelled_ticks(ax.yaxis)), 3, ax.get_ylabel())
        for r, factor in enumerate(factors):
            row = fig.axes[r * len(metrics):(r + 1) * len(metrics)]
            self.assertEqual([ax.get_xlabel() for ax in row], [factor] * len(metrics))
            for ax in row:  # the points are that factor's draws
                self.assertEqual(sorted(ax.collections[0].get_offsets()[:, 0]),
                                 sorted(float(row_[factor]) for rs in rows.values() for row_ in rs))
        plot_robustness.plt.close(fig)

    def test_plot_estimation_writes_its_figures(self):
        self.expect_figures("plot_estimation.py", self.copy(self.sensing_dir, "sensing_ok"),
                            ["estimation_error", "estimation_innovations"])

    def test_plot_estimation_scales_to_the_steady_part_and_marks_the_clipped_spike(self):
        # The gust at 1 s makes the horizontal sigma jump ten- to a hundredfold for 0.1 s; scaled to that peak, as
        # before, the steady error was a flat line. The x, y, vx, vy panels clip it: the limit below the peak, the
        # peak after the onset, at least 90 % of every curve's samples inside, orange marks at the edge and the
        # peak written in the right-hand title. The z panel, without a spike, keeps matplotlib's own limits.
        plot_estimation = tool_module("plot_estimation")
        fig = plot_estimation.error_figure(plot_estimation.load(os.path.join(self.sensing_dir, "timeseries.csv")))
        panels = {ax.get_title(loc="left"): ax for ax in fig.axes}
        for name in ("x position [m]", "y position [m]", "vx velocity [m/s]", "vy velocity [m/s]"):
            ax = panels[name]
            note = ax.get_title(loc="right")
            self.assertTrue(note.startswith("clipped: peak "), f"{name}: {note!r}")
            self.assertGreaterEqual(float(note.split(" at ")[1].rstrip(" s")), 1.0, note)
            lo, hi = ax.get_ylim()
            curves = [line.get_ydata() for line in ax.get_lines() if line.get_linestyle() != "None"]
            peak = max(abs(v) for curve in curves for v in curve)
            self.assertLess(hi, peak / 3, name)
            self.assertEqual(lo, -hi)
            for curve in curves:
                inside = sum(1 for v in curve if lo <= v <= hi) / len(curve)
                self.assertGreaterEqual(inside, 0.9, name)
            marks = [line for line in ax.get_lines() if line.get_marker() in ("^", "v")]
            self.assertTrue(marks and all(len(line.get_xdata()) for line in marks), name)
        self.assertEqual(panels["z position [m]"].get_title(loc="right"), "")
        plot_estimation.plt.close(fig)

    def test_plot_robustness_draws_a_study_without_a_gust(self):
        # No gust: no peak after it, so one panel (the rms) instead of a log axis with nothing on it.
        folder = os.path.join(self.work, "robustness_no_gust")
        r = run([CLI, "robustness", SCENARIO, "--scale", "vehicle.mass_kg=0.9:1.1", "--samples", "2", "--quiet",
                 "--controllers"] + CONTROLLERS + ["--out", folder, "--set", "duration_s=3",
                                                   "--set", "wind.gust.enabled=false"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.expect_figures("plot_robustness.py", folder, ["robustness_cdf", "robustness_scatter"])

    def test_missing_or_empty_folder_is_named(self):
        empty = os.path.join(self.work, "empty")
        os.makedirs(empty, exist_ok=True)
        for name, expected in (("plot_run.py", "timeseries.csv"), ("plot_compare.py", "comparison.json"),
                               ("plot_robustness.py", "robustness.csv")):
            self.expect_clear_error(name, empty, expected)
            self.expect_clear_error(name, os.path.join(self.work, "does_not_exist"), expected)

    def test_no_argument_prints_the_usage_and_fails(self):
        for name in ("plot_run.py", "plot_compare.py", "plot_robustness.py"):
            r = run([PYTHON, os.path.join(TOOLS, name)])
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("Usage", r.stderr)

    def test_malformed_run_folder_is_a_clear_error(self):
        folder = self.copy(self.run_dir, "run_bad_number")
        csv_path = os.path.join(folder, "timeseries.csv")
        with open(csv_path) as f:
            lines = f.read().splitlines()
        cells = lines[3].split(",")
        cells[1] = "abc"
        lines[3] = ",".join(cells)
        with open(csv_path, "w") as f:
            f.write("\n".join(lines) + "\n")
        self.expect_clear_error("plot_run.py", folder, "line 4")

        folder = self.copy(self.run_dir, "run_short_row")
        csv_path = os.path.join(folder, "timeseries.csv")
        with open(csv_path, "a") as f:
            f.write("1.0,2.0\n")
        self.expect_clear_error("plot_run.py", folder, "columns")

        folder = self.copy(self.run_dir, "run_bad_json")
        with open(os.path.join(folder, "summary.json"), "w") as f:
            f.write("{ not json")
        self.expect_clear_error("plot_run.py", folder, "JSON")

        folder = self.copy(self.run_dir, "run_header_only")
        with open(os.path.join(folder, "timeseries.csv")) as f:
            header = f.readline()
        with open(os.path.join(folder, "timeseries.csv"), "w") as f:
            f.write(header)
        self.expect_clear_error("plot_run.py", folder, "no samples")

    def test_malformed_compare_folder_is_a_clear_error(self):
        folder = self.copy(self.compare_dir, "compare_missing_run")
        shutil.rmtree(os.path.join(folder, "cascaded_pid"))
        self.expect_clear_error("plot_compare.py", folder, "cascaded_pid")

        folder = self.copy(self.compare_dir, "compare_no_controllers_key")
        with open(os.path.join(folder, "comparison.json"), "w") as f:
            json.dump({"scenario": "x"}, f)
        self.expect_clear_error("plot_compare.py", folder, "controllers")

    def test_malformed_robustness_folder_is_a_clear_error(self):
        folder = self.copy(self.robustness_dir, "robustness_bad_json")
        with open(os.path.join(folder, "robustness.json"), "w") as f:
            f.write("[1, 2")
        self.expect_clear_error("plot_robustness.py", folder, "JSON")

        folder = self.copy(self.robustness_dir, "robustness_empty_csv")
        open(os.path.join(folder, "robustness.csv"), "w").close()
        self.expect_clear_error("plot_robustness.py", folder, "robustness")


    def test_tuning_report_pools_the_studies_with_helitracks_quantile(self):
        # Two hand-made studies: the quantiles of known values, a never-recovered flight as +inf, a failed flight
        # counted as +inf in every metric.
        header = ("controller,sample,f_factor,rms_pos_error_last10s_m,max_pos_error_after_gust_m,max_pos_error_m,"
                  "saturated_fraction,inputs_within_limits,failed,recovery_time_s\n")
        a = os.path.join(self.work, "report_a")
        b = os.path.join(self.work, "report_b")
        for folder, rows in ((a, ["x,0,1,1,10,1,0,1,0,2", "x,1,1,2,20,1,0,1,0,4", "y,0,1,5,1,1,0,1,0,inf",
                                  "y,1,1,6,2,1,0,1,0,1"]),
                             (b, ["x,0,1,3,,1,0,1,0,", "x,1,1,4,,1,0,1,0,", "y,0,1,7,,1,0,1,1,",
                                  "y,1,1,8,,1,0,1,0,"])):
            os.makedirs(folder, exist_ok=True)
            with open(os.path.join(folder, "robustness.csv"), "w") as f:
                f.write(header + "\n".join(rows) + "\n")
        r = run([PYTHON, os.path.join(TOOLS, "tuning_report.py"), a, b])
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
                 for line in r.stdout.splitlines() if line.startswith("| x ") or line.startswith("| y ")}
        # x: rms 1, 2, 3, 4 -> median 2.5, p90 3.7; peak 10, 20 -> 15, 19; recovery 2, 4 -> 3, 3.8.
        self.assertEqual(lines["x"], ["2.5", "3.7", "15", "19", "3", "3.8", "4"])
        # y: rms 5, 6, inf (the failed flight), 8 -> median 7, p90 inf; peak 1, 2, inf (failed) -> 2, inf;
        # recovery inf (never), 1, inf (failed) -> inf, inf.
        self.assertEqual(lines["y"], ["7", "inf", "2", "inf", "inf", "inf", "4"])
        self.assertIn("rms last 10 s [m] median: lowest x", r.stdout)
        missing = run([PYTHON, os.path.join(TOOLS, "tuning_report.py"), os.path.join(self.work, "nothing_here")])
        self.assertNotEqual(missing.returncode, 0)
        self.assertIn("cannot read", missing.stderr + missing.stdout)
        self.assertNotIn("Traceback", missing.stderr)

    def test_plot_analysis_draws_a_bode_per_loop_with_the_margins_it_was_given(self):
        folder = os.path.join(self.work, "analysis")
        r = run([CLI, "analyze", os.path.join(SOURCE_DIR, "config", "analysis", "hover_paper.yaml"), "--break",
                 "actuator.tilt_lon_rad", "--break", "actuator.thrust_main_n", "--sweep", "40", "--quiet",
                 "--out", folder])
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run([PYTHON, os.path.join(TOOLS, "plot_analysis.py"), folder])
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("bode_tilt_lon_rad.png", "bode_thrust_main_n.png", "nichols.png"):
            self.assertTrue(os.path.getsize(os.path.join(folder, name)) > 10000, name)
        # The phase is shifted by whole turns so that the crossover reads against -180 deg.
        with open(os.path.join(folder, "analysis.json")) as f:
            loop = json.load(f)["loops"][0]
        m, resp = loop["margins"], loop["response"]
        k = min(range(len(resp["frequency_hz"])), key=lambda i: abs(resp["frequency_hz"][i] - m["crossover_hz"]))
        self.assertTrue(-360.0 < resp["phase_deg"][k] <= 0.0, resp["phase_deg"][k])
        self.assertAlmostEqual(resp["phase_deg"][k] + 180.0, m["phase_margin_deg"], delta=10.0)

    def test_plot_identify_draws_each_response_and_the_validation_it_was_given(self):
        flight, check = os.path.join(self.work, "chirps"), os.path.join(self.work, "doublets")
        for scenario, folder in (("hover_chirps_rtk.yaml", flight), ("hover_doublets_rtk.yaml", check)):
            r = run([CLI, "run", os.path.join(SOURCE_DIR, "config", "identify", scenario), "--sensor-log", "--quiet",
                     "--out", folder])
            self.assertEqual(r.returncode, 0, r.stderr)
        folder = os.path.join(self.work, "identify")
        r = run([CLI, "identify", os.path.join(flight, "sensor_log"), "--vehicle",
                 os.path.join(SOURCE_DIR, "config", "vehicles", "xcell60.yaml"), "--validate",
                 os.path.join(check, "sensor_log"), "--quiet", "--out", folder])
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run([PYTHON, os.path.join(TOOLS, "plot_identify.py"), folder])
        self.assertEqual(r.returncode, 0, r.stderr)
        # One column per fitted response (six), one row per checked output of the validation.
        height, width = plt_image_size(os.path.join(folder, "responses.png"))
        self.assertGreater(width, 2.5 * height)
        with open(os.path.join(folder, "identify.json")) as f:
            checked = len(json.load(f)["validation"][0]["outputs"])
        height, width = plt_image_size(os.path.join(folder, "validation.png"))
        self.assertAlmostEqual(height / width, 1.9 * checked / 8.0, delta=0.15)


def plt_image_size(path):
    """(height, width) in pixels of a PNG."""
    import matplotlib.image
    return matplotlib.image.imread(path).shape[:2]


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    CLI = os.path.abspath(sys.argv.pop(1))
    unittest.main()
