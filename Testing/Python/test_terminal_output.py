# SPDX-License-Identifier: BSD-3-Clause
"""What a module prints for a person at a terminal and for a host (obscura::Module): run on pseudo-terminals (the
`pty` module) a module draws a one-line bar on stderr and prints its results for reading, ObscuraVolumeInfo a
geometry and statistics table, the others `name: value` lines; through pipes, or with --returnparameterfile, it
prints the Execution-Model progress lines, and the same results after them."""
import os
import pty
import re
import select
import shutil
import subprocess
import unittest

from test_package_install import write_volume

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "terminal-output")
# write_volume's grid and values 0..23.
TABLE = ["Dimensions  4 x 3 x 2 (24 voxels)", "Spacing     0.5 x 0.75 x 1.25 mm", "Extent      2 x 2.25 x 2.5 mm",
         "Origin      -4, 2, 10 mm (LPS)", "Minimum     0", "Maximum     23", "Mean        11.5"]
PROGRESS = re.compile(r"<filter-progress>([0-9.]+)</filter-progress>")


def on_terminal(args):
    """Runs args with stdout and stderr on two pseudo-terminals; returns (exit code, stdout, stderr), the
    terminals' "\\r\\n" for a newline read back as "\\n"."""
    out_master, out_slave = pty.openpty()
    err_master, err_slave = pty.openpty()
    proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=out_slave, stderr=err_slave)
    os.close(out_slave)
    os.close(err_slave)
    text = {out_master: b"", err_master: b""}
    reading = [out_master, err_master]
    while reading:
        ready, _, _ = select.select(reading, [], [], 120)
        if not ready:
            proc.kill()
            raise AssertionError("%s: no output for 120 s" % args[0])
        for fd in ready:
            try:
                data = os.read(fd, 65536)
            except OSError:  # EIO: the child closed its side
                data = b""
            if data:
                text[fd] += data
            else:
                reading.remove(fd)
                os.close(fd)
    code = proc.wait(timeout=120)
    out, err = (text[fd].decode().replace("\r\n", "\n") for fd in (out_master, err_master))
    return code, out, err


def through_pipes(args):
    p = subprocess.run(args, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def return_parameters(path):
    with open(path) as f:
        return [tuple(line.rstrip("\n").split(" = ", 1)) for line in f]


class TerminalOutput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        cls.volume = os.path.join(TMP, "ramp.nrrd")
        write_volume(cls.volume)
        cls.info = [os.path.join(BIN, "ObscuraVolumeInfo"), cls.volume]

    def test_volume_info_on_a_terminal(self):
        code, out, err = on_terminal(self.info)
        self.assertEqual(code, 0, err)
        self.assertNotIn("<filter-", out)
        self.assertEqual(out.splitlines(), ["Volume      " + self.volume] + TABLE)
        # One line, redrawn: every stage on it, no newline, erased at the end.
        self.assertNotIn("\n", err)
        self.assertRegex(err, r"^\rReading \[\.{40}\] 0%")
        self.assertIn("\rStatistics [" + "#" * 40 + "] 100%", err)
        self.assertTrue(err.endswith("\r\033[K"), repr(err[-40:]))

    def test_volume_info_through_a_pipe(self):
        code, out, err = through_pipes(self.info)
        self.assertEqual(code, 0, err)
        self.assertEqual(err, "")
        lines = out.splitlines()
        self.assertIn("<filter-start><filter-name>Statistics</filter-name>"
                      "<filter-comment>Intensity range and mean</filter-comment></filter-start>", lines)
        # The results follow the progress lines.
        self.assertEqual(lines[-len(TABLE) - 1:], ["Volume      " + self.volume] + TABLE)
        self.assertTrue(all(line.startswith("<filter-") for line in lines[:-len(TABLE) - 1]), out)
        # At most one progress line per 1% step, the last one 1.00 in each stage.
        values = [float(v) for v in PROGRESS.findall(out)]
        self.assertLessEqual(len(values), 2 * 100)
        self.assertEqual(values.count(1.0), 2)

    def test_a_return_parameter_file_means_a_host(self):
        rp = os.path.join(TMP, "info.rp.txt")
        code, out, err = on_terminal(self.info + ["--returnparameterfile", rp])
        self.assertEqual(code, 0, err)
        self.assertEqual(err, "", "no bar under a host")
        self.assertIn("<filter-end><filter-name>Statistics</filter-name>", out)
        self.assertEqual(out.splitlines()[-len(TABLE):], TABLE)
        self.assertIn(("mean", "11.5"), return_parameters(rp))
        self.assertIn(("dimensions", "4,3,2"), return_parameters(rp))

    def test_other_modules_print_their_return_parameters(self):
        rp = os.path.join(TMP, "importance.rp.txt")
        args = [os.path.join(BIN, "ObscuraSpatialImportance"), self.volume, os.path.join(TMP, "delta.nrrd"),
                "--radius", "1", "--threads", "2"]
        code, _, err = through_pipes(args + ["--returnparameterfile", rp])
        self.assertEqual(code, 0, err)
        expected = ["%s: %s" % pair for pair in return_parameters(rp)]
        self.assertIn("threads: 2", expected)
        self.assertIn("maximum: ", "\n".join(expected))
        code, out, err = on_terminal(args)
        self.assertEqual(code, 0, err)
        self.assertEqual(out.splitlines(), expected)
        self.assertNotIn("\n", err)
        code, out, err = through_pipes(args)
        self.assertEqual(code, 0, err)
        self.assertEqual(out.splitlines()[-len(expected):], expected)
        self.assertIn("<filter-start>", out)

    def test_a_failure_leaves_the_bar_above_one_error_line(self):
        code, out, err = on_terminal([os.path.join(BIN, "ObscuraVolumeInfo"), os.path.join(TMP, "missing.nrrd")])
        self.assertEqual(code, 1)
        self.assertEqual(out, "")
        lines = err.rstrip("\n").split("\n")
        self.assertEqual(len(lines), 2, repr(err))
        self.assertTrue(lines[0].startswith("\rReading ["), repr(err))
        self.assertRegex(lines[1], r"^ObscuraVolumeInfo: error: .*missing\.nrrd")


if __name__ == "__main__":
    unittest.main()
