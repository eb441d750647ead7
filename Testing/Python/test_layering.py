# SPDX-License-Identifier: BSD-3-Clause
"""The folders' dependency direction (Logic/CMakeLists.txt): a file includes only headers of its own folder or of
folders below it, and a chapter includes only from earlier chapters."""
import os
import pathlib
import re
import unittest

SOURCE = pathlib.Path(os.environ.get("OBSCURA_SOURCE", pathlib.Path(__file__).resolve().parents[2]))

# Rank of each folder; a file may include from a strictly lower rank or from its own folder.
RANKS = {
    # The kernels' per-thread work, their entry points and launch, and the kernel check.
    "cuda/kernels": -2,
    "cuda": -1,
    "cuda/check": -0.5,
    "Logic/Core": 0,
    "Logic/IO": 1,
    "Logic/TransferFunction": 2,
    "Logic/RayCasting": 3,
    "Logic/Study": 4,
    # The chapters in thesis order: a chapter may build on an earlier one, never on a later one.
    "Logic/VisibilityChannel": 5.3,
    "Logic/ExplodedViews": 5.4,
    "Logic/Obscurances": 5.5,
    "Logic/VolumetricAO": 5.6,
    "Logic/SpatialImportance": 5.7,
    "Logic/TransferFunctionDesign": 5.8,
    "Logic": 6,
    # The host classes, a VTK module of their own (vtk.module) over the logic.
    "Logic/Host": 6.5,
    "Widgets": 7,
    "Widgets/Viewer": 8,
}
SUFFIXES = {".h", ".hxx", ".cxx", ".cu", ".cuh", ".hcu"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def folder_of(path):
    """The ranked folder a file belongs to (a folder's Testing/ and CLI/ belong to it), or None."""
    rel = path.relative_to(SOURCE).parent.as_posix()
    for part in ("/Testing", "/CLI"):
        if rel.endswith(part):
            rel = rel[: -len(part)]
    return rel if rel in RANKS else None


class Layering(unittest.TestCase):
    def sources(self):
        for top in ("cuda", "Logic", "Widgets"):
            for p in sorted((SOURCE / top).rglob("*")):
                if p.suffix in SUFFIXES:
                    yield p

    def test_every_folder_is_ranked(self):
        unranked = sorted({p.relative_to(SOURCE).parent.as_posix() for p in self.sources() if folder_of(p) is None})
        self.assertEqual(unranked, [], "folders without a rank in test_layering.py")

    def test_includes_point_down(self):
        owner = {}  # header name -> its folder
        for p in self.sources():
            if p.suffix in {".h", ".hxx", ".cuh", ".hcu"}:
                self.assertNotIn(p.name, owner, f"{p.name} exists in two folders")
                owner[p.name] = folder_of(p)
        self.assertGreater(len(owner), 50)
        wrong, checked = [], 0
        for p in self.sources():
            here = folder_of(p)
            for name in INCLUDE.findall(p.read_text(errors="replace")):
                there = owner.get(os.path.basename(name))
                if there is None or there == here:
                    continue  # ITK, VTK, generated headers, or the folder's own
                checked += 1
                if RANKS[there] >= RANKS[here]:
                    wrong.append(f"{p.relative_to(SOURCE)} includes {name} from {there}")
        self.assertGreater(checked, 100)
        self.assertEqual(wrong, [])

    def test_a_wrong_include_is_caught(self):
        # The rule itself: an earlier chapter including a later one, or Core including IO, is refused.
        self.assertGreater(RANKS["Logic/VolumetricAO"], RANKS["Logic/Obscurances"])
        self.assertGreaterEqual(RANKS["Logic/Core"], RANKS["cuda"])
        self.assertLess(RANKS["Logic/Core"], RANKS["Logic/IO"])


if __name__ == "__main__":
    unittest.main()
