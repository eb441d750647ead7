# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraAccuracyReport (./obscura bench --accuracy) gathers every error-against-time table of the benchmarks'
JSON, wherever a benchmark put it, into one page with a plot per table."""
import json
import os
import shutil
import subprocess
import unittest

BIN = os.environ["OBSCURA_PROGRAMS"]  # build/bin: a benchmark tool, not a module
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "accuracy-report")


def report(data):
    shutil.rmtree(TMP, ignore_errors=True)
    os.makedirs(TMP)
    return subprocess.run([os.path.join(BIN, "ObscuraAccuracyReport"), TMP], input=json.dumps(data),
                          capture_output=True, text=True, timeout=60)


class AccuracyReport(unittest.TestCase):
    def test_tables_are_found_at_any_depth(self):
        data = {
            "ObscuraBenchA": {"machine": "x", "speed": [{"seconds": 1.0, "ratio": 2.0}],  # no error: not a table
                              "ao_error_vs_time": [{"dataset": "CT_AVM", "rows": [
                                  {"viewpoints": 12, "seconds": 0.5, "mean_abs_error": 0.04, "p99_abs_error": 0.2},
                                  {"viewpoints": 42, "seconds": 1.5, "mean_abs_error": 0.01, "p99_abs_error": 0.07}]}]},
            "ObscuraBenchB": {"estimators": [{"estimator": "gaussian", "seconds": 0.3, "mean_error": 0.1},
                                             {"estimator": "cdf", "seconds": 0.2, "mean_error": 0.2}],
                              # times in milliseconds, errors as differences (a truncation study)
                              "truncation": [{"radius": 5, "truncated_3sigma_ms": 25.0, "mean_abs_difference": 0.01},
                                             {"radius": 10, "truncated_3sigma_ms": 62.0, "mean_abs_difference": 0.02}]},
        }
        proc = report(data)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(json.loads(proc.stdout)["tables"], 3)
        with open(os.path.join(TMP, "accuracy.json")) as f:
            tables = json.load(f)
        names = [t["approximation"] for t in tables]
        self.assertIn("ObscuraBenchA / ao_error_vs_time / CT_AVM / rows", names)
        self.assertIn("ObscuraBenchB / estimators", names)
        self.assertEqual(tables[names.index("ObscuraBenchB / estimators")]["rows"][1]["mean_error"], 0.2)
        with open(os.path.join(TMP, "accuracy.html")) as f:
            html = f.read()
        for text in ("viewpoints", "p99_abs_error", "gaussian", "0.07", "mean_abs_difference", "0.062"):
            self.assertIn(text, html)  # 62 ms shown as 0.062 s
        self.assertEqual(len([p for p in os.listdir(TMP) if p.endswith(".svg")]), 3)

    def test_input_without_tables_is_an_error(self):
        proc = report({"ObscuraBenchA": {"speed": [{"seconds": 1.0}]}})
        self.assertEqual(proc.returncode, 1)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)


if __name__ == "__main__":
    unittest.main()
