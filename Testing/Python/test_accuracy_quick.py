# SPDX-License-Identifier: BSD-3-Clause
"""The quick accuracy tables: every error-against-run-time table of the benchmarks in a small version (each program's
`--quick`: the same table code on the 32^3 phantom of obscura_bench::QuickPhantom, few settings), checked, and the
accuracy page built from their rows in out/accuracy/ (benchmarks.json, accuracy.json, accuracy.html, the charts and
accuracy.png, the page as Chromium shows it), so every ctest run leaves a current page. The full tables stay in
`./obscura bench --accuracy` (out/bench/).

What must hold, per table:
- the error falls as the cost rises along each ordered parameter (more viewpoints or directions, a smaller
  threshold, rays or samples closer, more bins), and the costliest setting of a count sweep takes longer than the
  cheapest;
- the default sits on or near the Pareto front: no setting that costs at most half the default's work (a count of
  the rays or samples the setting casts, see `work`: wall times of millisecond runs on a shared machine are noise)
  has an error below 1 / PARETO_FACTOR of the default's (and the default AO estimator, of the same cost as the
  others, is within PARETO_FACTOR of the best one's error);
- the reference is what the table names: the reference setting's own row has error 0 (the same computation), the
  exact method's row differs from the sampled exact count by float rounding only, the 3-sigma Gaussian lies within
  the tail-mass bound of the 12-sigma one, and the design's reference setting reaches what the reference measures."""
import json
import math
import os
import shutil
import subprocess
import time
import unittest

from test_accuracy_screenshot import check_page
from test_report_screenshot import CHROMIUM

BIN = os.environ["OBSCURA_PROGRAMS"]  # build/bin: the benchmark programs and the report
OUT = os.path.join(os.environ["OBSCURA_SOURCE"], "out", "accuracy")
PROGRAMS = ("ObscuraBenchVisibilityChannel", "ObscuraBenchObscurances", "ObscuraBenchSeparable",
            "ObscuraBenchTransferFunction", "ObscuraBenchExplodedView")
# Every table kind of the full benchmark: (program, a part of the table's name).
KINDS = (("ObscuraBenchVisibilityChannel", "ao_error_vs_time"), ("ObscuraBenchObscurances", "error_vs_time"),
         ("ObscuraBenchSeparable", "/ ao_error_vs_time"), ("ObscuraBenchSeparable", "ao_tangent_sphere_error_vs_time"),
         ("ObscuraBenchSeparable", "gaussian_truncation"), ("ObscuraBenchTransferFunction", "error_vs_time"),
         ("ObscuraBenchTransferFunction", "optimiser_extras"), ("ObscuraBenchExplodedView", "error_vs_time"))
# Near the front: within this factor of the error of any setting whose work is at most CHEAPER of the default's.
PARETO_FACTOR = 2.0
CHEAPER = 0.5
FLOAT_ROUNDING = 2.0 ** -25  # half an ulp of a share in [0.5, 1): what float storage adds to an exact share


def seconds(row):
    if "seconds" in row:
        return row["seconds"]
    key = "ms" if "ms" in row else next(k for k in row if k.endswith("_ms"))
    return row[key] / 1000.0


def work(row):
    """What a setting casts, up to a factor common to its table: the rays of the viewpoints (or directions) times
    the design's iterations, the entropy rate's rays (1 / x^2), samples (1 / y) or histogram bins. Deterministic, so
    the front does not move with the machine's load."""
    if "estimator" in row:  # the AO estimators share the box passes: checked against the best one's error instead
        return 1.0
    if "variant" in row:  # the optimiser's variants: the same casts per iteration
        return row["iterations"]
    if "iterations" in row:  # the design: a cast of every viewpoint per iteration
        return row["viewpoints"] * row["iterations"] / row["ray_spacing_voxels"] ** 2
    if "parameter" in row:
        power = {"raySpacing_x_mm": -2, "sampleDistance_y_mm": -1, "bins_N": 1}[row["parameter"]]
        return row["value"] ** power
    return row["viewpoints"] if "viewpoints" in row else row["directions"]


class QuickAccuracyTables(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(OUT, ignore_errors=True)
        os.makedirs(OUT)
        cls.failures, cls.data, cls.times = [], {}, {}
        for program in PROGRAMS:
            start = time.monotonic()
            proc = subprocess.run([os.path.join(BIN, program), os.environ.get("OBSCURA_SHARED", ""), "--quick"],
                                  capture_output=True, text=True, timeout=120)
            cls.times[program] = time.monotonic() - start
            if proc.returncode != 0:
                cls.failures.append("%s: exit %d: %s" % (program, proc.returncode, proc.stderr[-2000:]))
                continue
            cls.data[program] = json.loads(proc.stdout)
        print("quick tables' seconds: " + json.dumps({k: round(v, 1) for k, v in cls.times.items()}))
        with open(os.path.join(OUT, "benchmarks.json"), "w") as f:
            json.dump(cls.data, f, indent=1)
        with open(os.path.join(OUT, "benchmarks.json")) as f:
            cls.report = subprocess.run([os.path.join(BIN, "ObscuraAccuracyReport"), OUT], stdin=f,
                                        capture_output=True, text=True, timeout=60)
        cls.tables = []
        if cls.report.returncode == 0:
            with open(os.path.join(OUT, "accuracy.json")) as f:
                cls.tables = json.load(f)

    def table(self, *parts):
        """The tables whose name holds every one of parts."""
        return [t for t in self.tables if all(p in t["approximation"] for p in parts)]

    def test_every_program_ran_and_the_page_was_built(self):
        self.assertEqual(self.failures, [])
        self.assertEqual(self.report.returncode, 0, self.report.stderr)
        for program, part in KINDS:
            self.assertTrue(self.table(program, part), "no quick table %s %s" % (program, part))
        self.assertTrue(os.path.isfile(os.path.join(OUT, "accuracy.html")))

    def assertFalls(self, rows, key, label):
        """rows in order of rising cost: each error at most the one before (ties allowed: a reference's zeros)."""
        errors = [r[key] for r in rows]
        for a, b in zip(errors, errors[1:]):
            self.assertLessEqual(b, a, "%s: %s %s does not fall with the cost" % (label, key, errors))
        self.assertLess(errors[-1], errors[0], "%s: %s %s" % (label, key, errors))

    def test_error_falls_as_the_cost_rises(self):
        for t in self.table("ObscuraBenchVisibilityChannel") + self.table("ObscuraBenchObscurances"):
            key = "viewpoints" if "viewpoints" in t["rows"][0] else "directions"
            rows = sorted(t["rows"], key=lambda r: r[key])
            self.assertGreaterEqual(len(rows), 3, t["approximation"])
            self.assertFalls(rows, "mean_abs_error", t["approximation"])
            self.assertGreater(seconds(rows[-1]), seconds(rows[0]), t["approximation"])  # 50x the rays
        for t in self.table("ObscuraBenchTransferFunction", "error_vs_time"):
            for knob, cheapest_first in (("threshold", lambda r: -r["threshold"]), ("viewpoints", None),
                                         ("ray_spacing_voxels", lambda r: -r["ray_spacing_voxels"])):
                rows = sorted([r for r in t["rows"] if r["knob"] == knob], key=cheapest_first or (lambda r: r[knob]))
                self.assertFalls(rows, "divergence_reference", "%s by %s" % (t["approximation"], knob))
                if knob == "threshold":  # the cost of a smaller threshold is iterations
                    self.assertGreater(rows[-1]["iterations"], rows[0]["iterations"])
        for t in self.table("ObscuraBenchExplodedView"):
            for parameter in ("raySpacing_x_mm", "sampleDistance_y_mm", "bins_N"):
                # Listed densest first: reversed, the rows go from the cheapest to the costliest.
                rows = [r for r in t["rows"] if r["parameter"] == parameter][::-1]
                self.assertFalls(rows, "mean_abs_rate_error_bits", "%s by %s" % (t["approximation"], parameter))
                if parameter == "raySpacing_x_mm":  # 64x the rays
                    self.assertGreater(seconds(rows[-1]), seconds(rows[0]))

    def test_default_is_near_the_pareto_front(self):
        checked = 0
        for t in self.tables:
            # Rows are comparable when they share a reference: one sweep of the entropy rates, one beta of a design.
            group = next((k for k in ("parameter", "beta") if k in t["rows"][0]), None)
            for d in t["default_rows"]:
                default = t["rows"][d]
                rows = [r for r in t["rows"] if group is None or r[group] == default[group]]
                cheaper = [r[t["error"]] for r in rows if work(r) <= CHEAPER * work(default)]
                if cheaper:
                    self.assertLessEqual(default[t["error"]], PARETO_FACTOR * min(cheaper),
                                         "%s: the default %s is off the front" % (t["approximation"], default))
                checked += 1
        # The AO estimators share the box passes, so their times differ by noise more than by cost (none is clearly
        # cheaper): the default must be within the factor of the best estimator's error, whatever its time.
        for t in self.table("ObscuraBenchSeparable", "/ ao_error_vs_time"):
            default = t["rows"][t["default_rows"][0]]
            best = min(r[t["error"]] for r in t["rows"] if not r["estimator"].startswith("d_exact"))
            self.assertLessEqual(default[t["error"]], PARETO_FACTOR * best, t["approximation"])
        # The default of each table that has one: viewpoints, directions, the AO estimator (2 radii), the design's
        # setting, the optimiser (2 betas), the entropy rate's three parameters.
        self.assertGreaterEqual(checked, 10)

    def test_reference_is_what_the_table_names(self):
        for program, key, count in (("ObscuraBenchVisibilityChannel", "viewpoints", "reference_viewpoints"),
                                    ("ObscuraBenchObscurances", "directions", "reference_directions")):
            for name, raw in self.raw_tables(program):
                own = [r for r in raw["rows" if "rows" in raw else "runs"] if r[key] == raw[count]]
                self.assertEqual(len(own), 1, name)
                errors = {k: v for k, v in own[0].items() if "error" in k}
                self.assertEqual(set(errors.values()), {0.0}, name)
        separable = self.data.get("ObscuraBenchSeparable", {})
        for kind, exact in (("ao_error_vs_time", "d_exact"), ("ao_tangent_sphere_error_vs_time", "d_exact_tangent")):
            self.assertTrue(separable.get(kind), kind)
            for table in separable.get(kind, []):
                row = next(r for r in table["estimators"] if r["estimator"] == exact)
                self.assertEqual(table["sampled_voxels"], 32 ** 3)  # every voxel
                for k in ("mean_abs_error_all", "p99_abs_error_all", "mean_abs_error_visible"):
                    self.assertLessEqual(row[k], FLOAT_ROUNDING, (kind, table["radius_voxels"], k))
        for table in separable.get("gaussian_truncation", []):
            # Both are weighted means of the same clamped voxels; the 3-sigma weights are the 12-sigma ones (beyond
            # which the Gaussian is below 1e-31) given |offset| <= R on each axis, so they differ by at most the
            # mass the 12-sigma kernel puts outside that box times the intensity range, plus float rounding.
            r, sigma = table["radius_voxels"], table["sigma_voxels"]
            w = [math.exp(-0.5 * k * k / sigma ** 2) for k in range(-4 * r, 4 * r + 1)]
            inside = sum(w[3 * r:5 * r + 1]) / sum(w)
            bound = (1.0 - inside ** 3) * table["intensity_range"]
            self.assertLessEqual(table["max_abs_difference"], bound + 1e-5 * table["intensity_range"], table)
            self.assertGreater(table["max_abs_difference"], 0.0, table)  # the two truncations are not one
        design = self.data.get("ObscuraBenchTransferFunction", {}).get("error_vs_time_quick_phantom", {})
        self.assertIn("42 viewpoints, rays and samples 1 voxel apart", design.get("reference", ""))
        own = [r for r in design.get("rows", []) if r["viewpoints"] == 42 and r["ray_spacing_voxels"] == 1]
        self.assertEqual(len(own), 1)
        self.assertAlmostEqual(own[0]["divergence_reference"], own[0]["divergence_reached"], delta=1e-12)
        for t in self.table("ObscuraBenchExplodedView"):
            firsts = [r for i, r in enumerate(t["rows"]) if i == 0 or t["rows"][i - 1]["parameter"] != r["parameter"]]
            self.assertEqual(len(firsts), 3)
            for r in firsts:  # the densest setting of its sweep is the sweep's reference
                self.assertEqual((r["mean_abs_rate_error_bits"], r["axis_error_deg"]), (0.0, 0.0), r)

    def raw_tables(self, program):
        """(name, table object) of a program's tables that name a reference count."""
        found = []

        def walk(j, name):
            if isinstance(j, dict):
                if "reference_viewpoints" in j or "reference_directions" in j:
                    found.append((name, j))
                for k, v in j.items():
                    walk(v, name + " / " + k)
            elif isinstance(j, list):
                for v in j:
                    walk(v, name)

        walk(self.data.get(program, {}), program)
        self.assertTrue(found, program)
        return found

    @unittest.skipIf(CHROMIUM is None, "chromium is not installed")
    def test_page_reads_in_a_browser(self):
        self.assertEqual(self.report.returncode, 0, self.report.stderr)
        check_page(self, OUT)
        with open(os.path.join(OUT, "accuracy.html")) as f:
            page = f.read()
        self.assertEqual(page.count("<img "), len(self.tables))  # every table has its chart


if __name__ == "__main__":
    unittest.main()
