# SPDX-License-Identifier: BSD-3-Clause
"""Resources/Workflow/Snakefile over a cohort of two studies (a volume file and a real DICOM study directory), run
locally by Snakemake: every output is there, summary.csv holds each module's return parameters exactly as the
module returns them when run directly, a deleted study is recomputed alone, and a complete tree has nothing to do."""
import csv
import hashlib
import json
import os
import re
import shutil
import subprocess
import unittest

from test_report_screenshot import read_png

BIN = os.environ["OBSCURA_BIN"]
SOURCE = os.environ["OBSCURA_SOURCE"]
DATA = os.path.join(SOURCE, "Testing", "Data")
PYDICOM = os.environ.get("OBSCURA_PYDICOM_DATA", "/usr/lib/python3/dist-packages/pydicom/data/test_files")
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "snakemake-workflow")
SNAKEFILE = os.path.join(SOURCE, "Resources", "Workflow", "Snakefile")
SNAKEMAKE = shutil.which("snakemake")
TF = os.path.join(DATA, "test-ramp.vp.json")

# The studies: a synthetic 16^3 phantom and pydicom's CT study folder (its default series, CT5N: 16x16x5, HU).
STUDIES = {"phantom": ("phantom.mha", os.path.join(DATA, "test-volume.mha"), "16,16,16"),
           "ct": ("ct", os.path.join(PYDICOM, "dicomdirtests"), "16,16,5")}
CONFIG = {"bin": BIN, "studies": os.path.join(TMP, "studies"), "results": "results", "threads": 1,
          "transferFunction": TF,
          "visibility": {"viewpoints": 12}, "obscurances": {"directions": 12, "dmax": 4},
          "volumetricAO": {"radius": 2}, "spatialImportance": {"radius": 2},
          "render": {"ambient": "visibility", "size": [40, 30], "viewpoint": 3}}


def direct_commands(volume, out):
    """What the workflow must run for one study with CONFIG, written out here independently of the Snakefile:
    step -> (command line, return parameter file, output file or None)."""
    def step(name, module, args, output=None):
        rp = os.path.join(out, name + ".txt")
        return name, ([os.path.join(BIN, module), volume] + args + ["--threads", "1", "--returnparameterfile", rp],
                      rp, output)

    ao = os.path.join(out, "ambient-occlusion.nrrd")
    steps = [
        step("info", "ObscuraVolumeInfo", []),
        step("visibility", "ObscuraVisibilityChannel", ["--ambientOcclusion", ao, "--transferFunction", TF,
                                                        "--viewpoints", "12", "--raySpacing", "0"], ao),
        step("obscurances", "ObscuraObscurances", [os.path.join(out, "obscurances.nrrd"), "--directions", "12",
                                                   "--dmax", "4", "--rho", "sqrt", "--density", "intensity"],
             os.path.join(out, "obscurances.nrrd")),
        step("volumetricAO", "ObscuraVolumetricAO", [os.path.join(out, "volumetric-ao.nrrd"), "--radius", "2",
                                                     "--method", "cdf"], os.path.join(out, "volumetric-ao.nrrd")),
        step("spatialImportance", "ObscuraSpatialImportance", [os.path.join(out, "spatial-importance.nrrd"),
                                                               "--radius", "2"],
             os.path.join(out, "spatial-importance.nrrd")),
        step("render", "ObscuraRender", [os.path.join(out, "render.png"), "--ambient", ao, "--transferFunction", TF,
                                         "--ambientMode", "scale", "--size", "40,30", "--viewpoints", "12",
                                         "--viewpoint", "3"], os.path.join(out, "render.png")),
    ]
    return dict(steps)


# The workflow's file for each step's return parameters, in its study folder.
WORKFLOW_RP = {"info": "info.txt", "visibility": "visibility.txt", "obscurances": "obscurances.txt",
               "volumetricAO": "volumetric-ao.txt", "spatialImportance": "spatial-importance.txt",
               "render": "render.txt"}


def return_parameters(path):
    with open(path) as f:
        return dict(line.rstrip("\n").split(" = ", 1) for line in f if " = " in line)


def nrrd_sizes(path):
    with open(path, "rb") as f:
        head = f.read(4096)
    assert head.startswith(b"NRRD"), path
    return re.search(rb"\nsizes: ([0-9 ]+)\n", head).group(1).decode().replace(" ", ",")


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def tree(folder):
    """path -> (mtime_ns, sha256) of every file under folder."""
    found = {}
    for root, _, files in os.walk(folder):
        for name in files:
            path = os.path.join(root, name)
            found[path] = (os.stat(path).st_mtime_ns, digest(path))
    return found


def jobs_run(output):
    """{(rule, study or None)} of the jobs Snakemake reports it started."""
    jobs = set()
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", output):
        rule = re.match(r"(?:local)?rule (\w+):", block)
        if rule:
            study = re.search(r"^\s+wildcards: study=(\S+)$", block, re.M)
            jobs.add((rule.group(1), study.group(1) if study else None))
    return jobs


@unittest.skipIf(SNAKEMAKE is None, "snakemake is not installed")
class SnakemakeWorkflow(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(os.path.join(TMP, "studies"))
        for entry, source, _ in STUDIES.values():
            os.symlink(source, os.path.join(TMP, "studies", entry))
        with open(os.path.join(TMP, "studies", "notes.txt"), "w") as f:
            f.write("not a study: the workflow skips files that are not volumes\n")
        cls.config = os.path.join(TMP, "config.json")
        with open(cls.config, "w") as f:
            json.dump(CONFIG, f)
        cls.results = os.path.join(TMP, "results")

    def snakemake(self, *extra):
        proc = subprocess.run([SNAKEMAKE, "--cores", "2", "-s", SNAKEFILE, "--configfile", self.config,
                               "--directory", TMP] + list(extra),
                              capture_output=True, text=True, timeout=300,
                              env=dict(os.environ, XDG_CACHE_HOME=os.path.join(TMP, "cache")))
        output = proc.stdout + proc.stderr
        self.assertEqual(proc.returncode, 0, output[-4000:])
        return output

    def resume(self, remove, expected_jobs, recomputed):
        """Runs remove(), then the workflow again: exactly expected_jobs (+ summary, all) run, files under results
        whose relative path starts with one of recomputed (and summary.csv) are newer with the same bytes (logs
        hold run times), every other file is untouched. Returns the new tree."""
        before = tree(self.results)
        remove()
        output = self.snakemake()
        self.assertEqual(jobs_run(output), expected_jobs | {("summary", None), ("all", None)})
        after = tree(self.results)
        self.assertEqual(set(after), set(before))
        for path, (mtime, sha) in before.items():
            relative = os.path.relpath(path, self.results)
            if relative.startswith(recomputed) or relative == "summary.csv":
                self.assertGreater(after[path][0], mtime, path + " was not recomputed")
            else:
                self.assertEqual(after[path][0], mtime, path + " was rewritten")
            if not relative.startswith("logs" + os.sep):
                self.assertEqual(after[path][1], sha, path)
        return after

    def test_cohort_outputs_resume_and_dry_run(self):
        first = self.snakemake()
        per_study = {rule for rule in WORKFLOW_RP}
        self.assertEqual(jobs_run(first), {(rule, study) for rule in per_study for study in STUDIES} |
                         {("summary", None), ("all", None)})

        # Every output, with the geometry of its study and the parameters of the config.
        for study, (_, source, dimensions) in STUDIES.items():
            folder = os.path.join(self.results, study)
            for name in ("ambient-occlusion.nrrd", "obscurances.nrrd", "volumetric-ao.nrrd",
                         "spatial-importance.nrrd"):
                self.assertEqual(nrrd_sizes(os.path.join(folder, name)), dimensions, name)
            self.assertEqual(read_png(os.path.join(folder, "render.png"))[:2], (40, 30))
            rp = {step: return_parameters(os.path.join(folder, name)) for step, name in WORKFLOW_RP.items()}
            self.assertEqual(rp["info"]["dimensions"], dimensions)
            self.assertEqual(rp["visibility"]["viewpointsUsed"], "12")
            self.assertEqual(rp["obscurances"]["directions"], "12")
            for step in ("volumetricAO", "spatialImportance"):  # one radius, or one per axis
                self.assertEqual(set(rp[step]["radiusVoxels"].split(",")), {"2"}, step)
            self.assertGreater(float(rp["visibility"]["maximumVOMI"]), 0)
            self.assertLessEqual(0, float(rp["obscurances"]["obscuranceMinimum"]))
            self.assertLessEqual(float(rp["obscurances"]["obscuranceMinimum"]),
                                 float(rp["obscurances"]["obscuranceMean"]))
            self.assertLessEqual(float(rp["obscurances"]["obscuranceMean"]), 1)
            self.assertTrue(0 <= float(rp["volumetricAO"]["meanOcclusion"]) <= 1)
            self.assertGreater(int(rp["render"]["renderSamples"]), 0)

        # summary.csv: one row per study holding exactly what each module returns when run directly.
        with open(os.path.join(self.results, "summary.csv"), newline="") as f:
            reader = csv.DictReader(f)
            rows = {row["study"]: row for row in reader}
            columns = reader.fieldnames
        self.assertEqual(sorted(rows), sorted(STUDIES))
        for study, (entry, source, _) in STUDIES.items():
            out = os.path.join(TMP, "direct", study)
            os.makedirs(out)
            expected = {"study": study, "input": os.path.join(CONFIG["studies"], entry)}
            for step, (command, rp, output) in direct_commands(source, out).items():
                proc = subprocess.run(command, capture_output=True, text=True, timeout=120)
                self.assertEqual(proc.returncode, 0, proc.stderr)
                expected.update({step + "." + key: value for key, value in return_parameters(rp).items()})
                if output:  # the same bytes as the workflow's output
                    self.assertEqual(digest(output), digest(os.path.join(self.results, study,
                                                                         os.path.basename(output))), output)
            self.assertEqual(rows[study], expected)
            self.assertEqual(set(columns), set(expected))

        # Resume: remove one study's results; only that study's jobs (and the summary) run again, the other
        # study's files keep their times, and the recomputed files have the same bytes.
        after = self.resume(lambda: shutil.rmtree(os.path.join(self.results, "ct")),
                            {(rule, "ct") for rule in per_study}, ("ct" + os.sep, "logs/ct" + os.sep))
        # Remove one output file: its job alone runs again.
        after = self.resume(lambda: os.remove(os.path.join(self.results, "phantom", "obscurances.nrrd")),
                            {("obscurances", "phantom")},
                            ("phantom/obscurances.", "logs/phantom/obscurances.log"))

        # A complete tree: a dry run has nothing to do and touches nothing.
        dry = self.snakemake("-n")
        self.assertIn("Nothing to be done", dry)
        self.assertEqual(jobs_run(dry), set())
        self.assertEqual(tree(self.results), after)

    def test_a_broken_study_fails_with_the_module_error_and_no_outputs(self):
        folder = os.path.join(TMP, "broken")
        os.makedirs(os.path.join(folder, "studies"))
        with open(os.path.join(folder, "studies", "broken.nrrd"), "w") as f:
            f.write("not a volume\n")
        config = os.path.join(folder, "config.json")
        with open(config, "w") as f:
            json.dump(dict(CONFIG, studies=os.path.join(folder, "studies")), f)
        proc = subprocess.run([SNAKEMAKE, "--cores", "2", "--keep-going", "-s", SNAKEFILE, "--configfile", config,
                               "--directory", folder], capture_output=True, text=True, timeout=300,
                              env=dict(os.environ, XDG_CACHE_HOME=os.path.join(folder, "cache")))
        self.assertNotEqual(proc.returncode, 0)
        with open(os.path.join(folder, "results", "logs", "broken", "info.log")) as f:
            self.assertIn("ObscuraVolumeInfo: error: " + os.path.join(folder, "studies", "broken.nrrd") + ": ",
                          f.read())
        self.assertEqual(os.listdir(os.path.join(folder, "results")), ["logs"])  # no output, no summary


if __name__ == "__main__":
    unittest.main()
