#!/usr/bin/python3
"""The figure tools of tools/ run on small result folders made by the helitrack program.

Usage (ctest runs it): /usr/bin/python3 tests/tools/test_plot_tools.py PATH/TO/helitrack
Each tool must write its figures (PNG and PDF) from a real result folder, and end with one line naming the problem
and a non-zero exit status, never a Python traceback, on a folder that is missing, empty or malformed.
"""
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
CLI = None  # set from argv
SCENARIO = os.path.join(SOURCE_DIR, "config", "paper_helix.yaml")
CONTROLLERS = [os.path.join(SOURCE_DIR, "config", "controllers", name)
               for name in ("mpc_backstepping_paper.yaml", "cascaded_pid.yaml")]
# 3 s flights with the gust at 1 s: every figure has a gust to mark, and little to draw.
SHORT = ["--set", "duration_s=3", "--set", "wind.gust.onset_s=1"]


def run(args, **kwargs):
    return subprocess.run(args, capture_output=True, text=True, timeout=300, **kwargs)


class PlotTools(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="helitrack_plot_tools_")
        cls.run_dir = os.path.join(cls.work, "run")
        cls.compare_dir = os.path.join(cls.work, "compare")
        cls.robustness_dir = os.path.join(cls.work, "robustness")
        for args in ([CLI, "run", SCENARIO, "--quiet", "--out", cls.run_dir] + SHORT,
                     [CLI, "compare", SCENARIO, "--controllers"] + CONTROLLERS + ["--out", cls.compare_dir] + SHORT,
                     [CLI, "robustness", SCENARIO, "--scale", "vehicle.mass_kg=0.9:1.1", "--samples", "2",
                      "--out", cls.robustness_dir] + SHORT):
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

    def test_plot_compare_writes_the_overlays(self):
        self.expect_figures("plot_compare.py", self.copy(self.compare_dir, "compare_ok"),
                            ["compare_position_error", "compare_inputs", "compare_tilt"])

    def test_plot_robustness_writes_the_distributions(self):
        self.expect_figures("plot_robustness.py", self.copy(self.robustness_dir, "robustness_ok"),
                            ["robustness_cdf", "robustness_scatter"])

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


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    CLI = os.path.abspath(sys.argv.pop(1))
    unittest.main()
