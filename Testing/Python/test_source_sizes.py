# SPDX-License-Identifier: BSD-3-Clause
"""Sizes and licence of the production sources (issue 29, item 4): no function over 100 lines, no file over 600, an
SPDX line at the head of every source, and the LICENSE the module descriptions declare.

What is not yet split is listed in LEFT with its count; the test fails when a file gains a long function or grows past
600 lines, and also when a listed file has been split further than the list says (so the list only shrinks)."""
import os
import pathlib
import re
import subprocess
import unittest

SOURCE = pathlib.Path(os.environ.get("OBSCURA_SOURCE", pathlib.Path(__file__).resolve().parents[2]))
MAX_FUNCTION_LINES = 100
MAX_FILE_LINES = 600
CODE = re.compile(r"\.(h|hxx|cxx|cu|cuh)$")

# file -> (functions over MAX_FUNCTION_LINES, whether the file is over MAX_FILE_LINES): what is left to split.
LEFT = {}


def tracked_files():
    out = subprocess.run(["git", "-C", str(SOURCE), "ls-files"], capture_output=True, text=True)
    if out.returncode != 0:  # an exported tree without git: every file under the source folder
        return sorted(str(p.relative_to(SOURCE)) for p in SOURCE.rglob("*") if p.is_file() and ".git" not in p.parts)
    return out.stdout.split()


def production_sources():
    return [f for f in tracked_files()
            if CODE.search(f) and "/Testing/" not in f and not f.startswith("Testing/")]


SIGNATURE_END = re.compile(r"(\)|const|override|noexcept|ITKv5_CONST|final)\s*$")
CONTROL = re.compile(r"^\s*(if|for|while|switch|else|do|catch)\b|\b(if|for|while|switch)\s*\(")


def long_functions(lines):
    """(first line, body lines) of each function body longer than MAX_FUNCTION_LINES. A body is a line holding only
    `{` after a line that ends a signature (clang-format's layout for the project: the brace of a function on a line
    of its own), up to the `}` at the same indentation."""
    found = []
    i = 1
    while i < len(lines):
        brace = re.match(r"^(\s*)\{\s*$", lines[i])
        previous = lines[i - 1]
        if brace and SIGNATURE_END.search(previous) and not CONTROL.search(previous):
            close = re.compile("^" + brace.group(1) + r"\}")
            j = i + 1
            while j < len(lines) and not close.match(lines[j]):
                j += 1
            if j - i - 1 > MAX_FUNCTION_LINES:
                found.append((i + 1, j - i - 1))
            i = j
        i += 1
    return found


class SourceSizesTest(unittest.TestCase):
    def test_functions_and_files_within_their_sizes(self):
        problems = []
        for f in production_sources():
            lines = (SOURCE / f).read_text(encoding="utf-8").split("\n")
            long = long_functions(lines)
            big = len(lines) > MAX_FILE_LINES
            allowed_long, allowed_big = LEFT.get(f, (0, False))
            if len(long) > allowed_long:
                problems.append(f"{f}: functions over {MAX_FUNCTION_LINES} lines at "
                                + ", ".join(f"line {at} ({n} lines)" for at, n in long))
            if big and not allowed_big:
                problems.append(f"{f}: {len(lines)} lines, over {MAX_FILE_LINES}")
            if f in LEFT and (len(long), big) != (allowed_long, allowed_big):
                if len(long) <= allowed_long and (big <= allowed_big):
                    problems.append(f"{f}: now {len(long)} long functions, big={big}: shorten its LEFT entry")
        for f in LEFT:
            if f not in production_sources():
                problems.append(f"{f}: listed in LEFT but not a production source any more")
        self.assertEqual(problems, [])

    def test_every_source_names_its_licence(self):
        script = re.compile(r"(\.(py|sh|cmake|yaml|supp|xml)|CMakeLists\.txt|\.in|Snakefile)$")
        missing = []
        for f in tracked_files():
            if CODE.search(f) or script.search(f) or f in ("obscura", ".ci/run"):
                head = (SOURCE / f).read_text(encoding="utf-8").split("\n")[:3]
                if not any("SPDX-License-Identifier: BSD-3-Clause" in line for line in head):
                    missing.append(f)
        self.assertEqual(missing, [])

    def test_the_licence_is_the_one_the_descriptions_declare(self):
        text = (SOURCE / "LICENSE").read_text(encoding="utf-8")
        self.assertTrue(text.startswith("BSD 3-Clause License"))
        for clause in ("1. Redistributions of source code", "2. Redistributions in binary form",
                       "3. Neither the name of the copyright holder"):
            self.assertIn(clause, text)
        for xml in sorted((SOURCE / "Resources" / "Modules").glob("*.xml")):
            self.assertIn("<license>BSD-3-Clause</license>", xml.read_text(encoding="utf-8"), xml.name)


if __name__ == "__main__":
    unittest.main()
