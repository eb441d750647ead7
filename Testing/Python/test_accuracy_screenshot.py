# SPDX-License-Identifier: BSD-3-Clause
"""accuracy.html as a browser shows it: a headless Chromium screenshot of the page (its size, not blank, the charts
in it), and each Pareto chart on its own: many colours inside its plot area (data drawn, not a blank or one-colour
chart). The input is Testing/Data/accuracy-benchmarks.json: every table layout the benchmark programs write."""
import os
import shutil
import subprocess
import unittest

from test_report_screenshot import CHROMIUM, check_screenshot, read_png, rgb_rows, screenshot_report

BIN = os.environ["OBSCURA_PROGRAMS"]  # build/bin: a benchmark tool, not a module
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "accuracy-screenshot")
# The SVG page (PlotStyle: 800 x 560 pt, drawn at 4/3 px a pt) and its plot area (the viewport, as fractions).
CHART = (1067, 747)
PLOT_AREA = (0.135, 0.66, 0.10, 0.87)  # x0, x1 from the left, y0, y1 from the top


def chart_colours(png):
    """(distinct colours, chromatic pixels, pixels) inside the plot area; chromatic: channels spread over 60."""
    width, height, _, _ = png
    rows = rgb_rows(png)
    x0, x1 = int(PLOT_AREA[0] * width), int(PLOT_AREA[1] * width)
    y0, y1 = int(PLOT_AREA[2] * height), int(PLOT_AREA[3] * height)
    colours, chromatic, total = set(), 0, 0
    for row in rows[y0:y1]:
        for x in range(x0, x1):
            rgb = row[3 * x:3 * x + 3]
            colours.add(rgb)
            chromatic += max(rgb) - min(rgb) > 60
            total += 1
    return len(colours), chromatic, total


def check_page(test, folder):
    """Screenshot of folder/accuracy.html into folder/accuracy.png, checked: the charts are SVGs drawn scaled, so the
    page itself is (its size, neither blank nor background)."""
    report, png = os.path.join(folder, "accuracy.html"), os.path.join(folder, "accuracy.png")
    shot = screenshot_report(report, png)
    test.assertEqual(shot.returncode, 0, shot.stderr[-2000:])
    test.assertEqual(check_screenshot(test, report, png, max_width=0), [])


@unittest.skipIf(CHROMIUM is None, "chromium is not installed")
class AccuracyScreenshot(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        with open(os.path.join(DATA, "accuracy-benchmarks.json")) as f:
            cls.proc = subprocess.run([os.path.join(BIN, "ObscuraAccuracyReport"), TMP], stdin=f,
                                      capture_output=True, text=True, timeout=120)

    def test_page_screenshot_shows_the_report(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        check_page(self, TMP)

    def test_every_table_has_a_chart_with_data_in_its_plot_area(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        charts = sorted(p for p in os.listdir(TMP) if p.endswith(".svg"))
        self.assertEqual(len(charts), 6)  # every table of the fixture
        for chart in charts:
            png = os.path.join(TMP, chart + ".png")
            shot = screenshot_report(os.path.join(TMP, chart), png, window=CHART)
            self.assertEqual(shot.returncode, 0, shot.stderr[-2000:])
            colours, chromatic, total = chart_colours(read_png(png))
            # White, grid grey and ink alone are 3 colours; markers, lines and their antialiasing give many more,
            # and the palette's colours are chromatic (a one-colour chart, or a blank one, has none).
            self.assertGreater(colours, 20, chart)
            self.assertGreater(chromatic, 0.001 * total, chart)

    def test_categorical_rows_are_not_joined(self):
        # The AO estimators are unordered: their chart has markers and the front only, no series in its legend.
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        with open(os.path.join(TMP, "accuracy.html")) as f:
            html = f.read()
        self.assertIn("the settings are unordered, so no line joins them", html)
        self.assertEqual(html.count("no line joins them"), 1)


if __name__ == "__main__":
    unittest.main()
