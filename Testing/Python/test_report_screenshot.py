# SPDX-License-Identifier: BSD-3-Clause
"""A scene's report.html as a browser shows it: a headless Chromium screenshot that has the requested size, is not
blank, and shows the report's renders pixel for pixel.

screenshot_report(report, png) and check_screenshot(testcase, report, png) work on any report, e.g. the demo's:
    proc = screenshot_report("out/demo/report.html", png); found = check_screenshot(self, "out/demo/report.html", png)
The test below runs them on the report of Testing/Data/test-scene.json."""
import html.parser
import os
import shutil
import struct
import subprocess
import tempfile
import unittest
import zlib

BIN = os.environ["OBSCURA_BIN"]
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "report-screenshot")
WINDOW = (1280, 2000)
CHROMIUM = shutil.which("chromium")


def read_png(path):
    """(width, height, channels, rows): an 8-bit greyscale/RGB/RGBA, non-interlaced PNG decoded with zlib and the
    five PNG row filters; rows is a list of bytes objects of width*channels samples."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(path + ": not a PNG")
    pos, idat, header = 8, [], None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(colour)
    if depth != 8 or channels is None or interlace:
        raise ValueError("%s: unsupported PNG (depth %d, colour type %d, interlace %d)" % (path, depth, colour,
                                                                                       interlace))
    raw = zlib.decompress(b"".join(idat))
    stride = width * channels
    rows, previous = [], bytes(stride)
    for y in range(height):
        start = y * (stride + 1)
        kind, line = raw[start], bytearray(raw[start + 1:start + 1 + stride])
        if kind == 1:  # Sub
            for i in range(channels, stride):
                line[i] = (line[i] + line[i - channels]) & 255
        elif kind == 2:  # Up
            line = bytearray((a + b) & 255 for a, b in zip(line, previous))
        elif kind == 3:  # Average
            for i in range(stride):
                left = line[i - channels] if i >= channels else 0
                line[i] = (line[i] + ((left + previous[i]) >> 1)) & 255
        elif kind == 4:  # Paeth
            for i in range(stride):
                a = line[i - channels] if i >= channels else 0
                b = previous[i]
                c = previous[i - channels] if i >= channels else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        elif kind != 0:
            raise ValueError("%s: bad PNG filter %d in row %d" % (path, kind, y))
        previous = bytes(line)
        rows.append(previous)
    return width, height, channels, rows


def rgb_rows(png):
    """The rows as RGB bytes (alpha dropped, grey expanded), so images of different colour types compare."""
    width, height, channels, rows = png
    if channels == 3:
        return rows
    if channels == 4:
        return [bytes(b for i, b in enumerate(row) if i % 4 != 3) for row in rows]
    grey = [row[::channels] for row in rows]
    return [bytes(v for g in row for v in (g, g, g)) for row in grey]


def screenshot_report(report, png, window=WINDOW, timeout=120):
    """Screenshot of the report (an .html path) by headless Chromium into png; returns the finished process."""
    home = tempfile.mkdtemp(prefix="chromium-home-", dir=os.path.dirname(os.path.abspath(png)))
    try:
        env = dict(os.environ, HOME=home, XDG_CONFIG_HOME=home, XDG_CACHE_HOME=home)
        return subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             "--force-device-scale-factor=1", "--user-data-dir=" + os.path.join(home, "profile"),
             "--screenshot=" + os.path.abspath(png), "--window-size=%d,%d" % window,
             "file://" + os.path.abspath(report)],
            capture_output=True, text=True, timeout=timeout, env=env)
    finally:
        shutil.rmtree(home, ignore_errors=True)


class _Images(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.sources = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.sources.append(dict(attrs).get("src"))


def report_images(report):
    """The PNG files a report shows with <img>, as paths next to the report."""
    parser = _Images()
    with open(report, encoding="utf-8") as f:
        parser.feed(f.read())
    folder = os.path.dirname(os.path.abspath(report))
    return [os.path.join(folder, src) for src in parser.sources if src and src.lower().endswith(".png")]


def find_image(page, image):
    """(x, y) where image's RGB rows appear unscaled in page's RGB rows, or None."""
    first, step = image[0], 3
    for y in range(len(page) - len(image) + 1):
        x = page[y].find(first)
        while x >= 0:
            if x % step == 0 and all(page[y + j][x:x + len(row)] == row for j, row in enumerate(image)):
                return x // step, y
            x = page[y].find(first, x + 1)
    return None


def check_screenshot(test, report, png, window=WINDOW, max_width=1024):
    """Asserts the screenshot png of report has the window's size and is not blank (many distinct colours, not
    all page background), and that the report's images appear in it unchanged, each showing more than one colour
    and more than the page background. Only PNGs no wider than max_width are compared (wider ones are drawn
    scaled to the report's 70em body); one further down than the window may be missing, but the first must be
    there. Returns the images found."""
    page_png = read_png(png)
    test.assertEqual(page_png[:2], window)
    page = rgb_rows(page_png)
    pixels = {}
    for row in page[::4]:
        for x in range(0, len(row), 12):
            pixels[row[x:x + 3]] = pixels.get(row[x:x + 3], 0) + 1
    background = max(pixels, key=pixels.get)
    test.assertGreater(len(pixels), 8, "the screenshot is blank: %d colours" % len(pixels))
    test.assertLess(pixels[background], 0.995 * sum(pixels.values()), "the screenshot is all background")
    found = []
    for path in report_images(report):
        image_png = read_png(path)
        if image_png[0] > max_width:
            continue
        image = rgb_rows(image_png)
        if find_image(page, image) is None:
            test.assertTrue(found, "%s, the report's first image, does not appear unchanged" % path)
            continue
        colours = {row[x:x + 3] for row in image for x in range(0, len(row), 3)}
        test.assertGreater(len(colours), 1, "%s is one flat colour" % path)
        test.assertTrue(colours - {background}, "%s shows only page background" % path)
        found.append(path)
    return found


@unittest.skipIf(CHROMIUM is None, "chromium is not installed")
class ReportScreenshot(unittest.TestCase):
    def test_scene_report_screenshot(self):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)
        scene = subprocess.run([os.path.join(BIN, "ObscuraScene"), os.path.join(DATA, "test-scene.json"),
                                "--outputDirectory", TMP], capture_output=True, text=True, timeout=120)
        self.assertEqual(scene.returncode, 0, scene.stderr)
        report = os.path.join(TMP, "report.html")
        png = os.path.join(TMP, "report.png")
        proc = screenshot_report(report, png)
        self.assertEqual(proc.returncode, 0, proc.stderr[-2000:])
        self.assertTrue(os.path.isfile(png), proc.stderr[-2000:])
        self.assertEqual(check_screenshot(self, report, png), [os.path.join(TMP, "render.png")])

    def test_session_report_screenshot(self):
        # The demo's page (ObscuraSession's report) on the small test session: renders are drawn scaled there,
        # so only the page itself is checked (its size, and that it is neither blank nor all background).
        out = os.path.join(TMP, "session")
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
        run = subprocess.run([os.path.join(BIN, "ObscuraSession"), os.path.join(DATA, "test-session.json"),
                              "--outputDirectory", out], capture_output=True, text=True, timeout=300)
        self.assertEqual(run.returncode, 0, run.stderr)
        report = os.path.join(out, "report.html")
        png = os.path.join(out, "report.png")
        proc = screenshot_report(report, png)
        self.assertEqual(proc.returncode, 0, proc.stderr[-2000:])
        self.assertEqual(check_screenshot(self, report, png, max_width=0), [])


class PngDecoder(unittest.TestCase):
    def test_every_row_filter_gives_the_pixels_back(self):
        # A 4x6 RGB image whose rows are written with the filters None, Sub, Up, Average, Paeth, Paeth, encoded here
        # from the PNG definition byte by byte: the decoder must give the pixels back.
        width, channels = 4, 3
        pixels = [bytes((37 * y + 101 * i + (y * i) ** 2) & 255 for i in range(width * channels)) for y in range(6)]

        def predictor(kind, a, b, c):
            if kind == 1:
                return a
            if kind == 2:
                return b
            if kind == 3:
                return (a + b) >> 1
            if kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                return a if pa <= pb and pa <= pc else b if pb <= pc else c
            return 0

        raw, previous = b"", bytes(width * channels)
        for y, row in enumerate(pixels):
            kind = min(y, 4)
            encoded = bytes((row[i] - predictor(kind, row[i - channels] if i >= channels else 0, previous[i],
                                                previous[i - channels] if i >= channels else 0)) & 255
                            for i in range(len(row)))
            raw += bytes([kind]) + encoded
            previous = row

        def chunk(kind, body):
            return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

        os.makedirs(TMP, exist_ok=True)
        path = os.path.join(TMP, "known.png")
        with open(path, "wb") as f:
            f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, 6, 8, 2, 0, 0, 0)) +
                    chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
        self.assertEqual(read_png(path), (width, 6, channels, pixels))


if __name__ == "__main__":
    unittest.main()
