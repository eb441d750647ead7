# SPDX-License-Identifier: BSD-3-Clause
"""ObscuraRender --turntable N as a host runs it: an animated GIF of N frames beside the image, looping, the same
bytes for any thread count, and a one-line error for a frame count it cannot make."""
import hashlib
import os
import shutil
import struct
import subprocess
import unittest

BIN = os.environ["OBSCURA_BIN"]
TMP = os.path.join(os.environ.get("OBSCURA_TEST_TMP", "/tmp"), "turntable-module")
DATA = os.path.join(os.environ["OBSCURA_SOURCE"], "Testing", "Data")


def gif_frames(path):
    """(width, height, frames, loops): a GIF walked block by block as its specification (GIF89a) lays it out."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:6] in (b"GIF87a", b"GIF89a"), path
    width, height, flags = struct.unpack("<HHB", data[6:11])
    pos = 13 + (3 * 2 ** ((flags & 7) + 1) if flags & 0x80 else 0)
    frames, loops = 0, False

    def skip_sub_blocks(p):
        while data[p]:
            p += data[p] + 1
        return p + 1

    while data[pos] != 0x3B:
        if data[pos] == 0x21:  # extension: label, then sub-blocks
            loops |= data[pos + 1] == 0xFF and data[pos + 3:pos + 14] == b"NETSCAPE2.0"  # the loop extension
            pos = skip_sub_blocks(pos + 2)
        elif data[pos] == 0x2C:  # image: descriptor, local colour table, LZW code size, sub-blocks
            local = data[pos + 9]
            pos += 10 + (3 * 2 ** ((local & 7) + 1) if local & 0x80 else 0)
            pos = skip_sub_blocks(pos + 1)
            frames += 1
        else:
            raise ValueError("%s: bad GIF block 0x%02x at %d" % (path, data[pos], pos))
    return width, height, frames, loops


class TurntableModule(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(TMP, ignore_errors=True)
        os.makedirs(TMP)

    def render(self, name, *args, threads="1"):
        out = os.path.join(TMP, name + ".png")
        proc = subprocess.run([os.path.join(BIN, "ObscuraRender"), os.path.join(DATA, "test-volume.mha"), out,
                               "--transferFunction", os.path.join(DATA, "test-ramp.vp.json"), "--size", "48,40",
                               "--threads", threads] + list(args), capture_output=True, text=True, timeout=300)
        return proc, out, os.path.join(TMP, name + "-turntable.gif")

    def test_turntable_is_a_looping_gif_the_same_for_any_thread_count(self):
        digests = []
        for threads in ("1", "2"):
            proc, image, gif = self.render("t" + threads, "--turntable", "6", "--viewpoints", "12", "--viewpoint",
                                           "2", threads=threads)
            self.assertEqual(proc.returncode, 0, proc.stderr)
            self.assertTrue(os.path.isfile(image))
            self.assertEqual(gif_frames(gif), (48, 40, 6, True))
            with open(gif, "rb") as f:
                digests.append(hashlib.sha256(f.read()).hexdigest())
        self.assertEqual(digests[0], digests[1])

    def test_no_turntable_writes_no_gif(self):
        proc, image, gif = self.render("plain")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertFalse(os.path.exists(gif))

    def test_a_frame_count_it_cannot_make_is_one_line_and_leaves_nothing(self):
        for frames in ("1", "361", "-2"):
            proc, image, gif = self.render("bad" + frames, "--turntable", frames)
            self.assertNotEqual(proc.returncode, 0)
            lines = proc.stderr.strip().splitlines()
            self.assertEqual(len(lines), 1, proc.stderr)
            self.assertIn("turntable", lines[0])
            self.assertFalse(os.path.exists(image))
            self.assertFalse(os.path.exists(gif))


if __name__ == "__main__":
    unittest.main()
