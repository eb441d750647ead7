# SPDX-License-Identifier: BSD-3-Clause
"""The host test: drives every command-line module the way an Execution-Model host (3D Slicer) does.

A module is a description Resources/Modules/<Module>.xml plus the executable $OBSCURA_BIN/<Module>. For each one
this test asks for `--xml`, validates it against the Execution-Model schema, reads its parameters, builds the
command line a host would build from them and runs it, then checks the contract of obscura::Module: exit codes,
one-line errors, outputs, return parameters and progress lines.

Values a generic host cannot invent (a transfer function file, a label map, a slow module's smaller settings) come
from an optional Testing/Data/<Module>.fixtures.json:

    {
      "parameters": {"<name>": <value>, ...},   # used instead of the XML default; strings may use the
                                                # placeholders {data} (Testing/Data), {volume} (the generated
                                                # test volume), {tmp} (this run's scratch directory), {shared}
                                                # (../shared); a list is passed comma-separated; true/false turn
                                                # a boolean flag on/off
      "returnParameters": ["<name>", ...],      # names the return parameter file must hold as well
      "timeout": 120,                           # seconds per run
      "slow": false                             # true: each flag is checked with --echo instead of a full run
    }

The schema does not admit <channel> on a simple parameter, so a module whose description validates cannot
declare its return parameters there; "returnParameters" lists them until the schema does.
"""
import json
import math
import os
import re
import shutil
import struct
import subprocess
import tempfile
import unittest
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.environ.get("OBSCURA_SOURCE", os.path.normpath(os.path.join(HERE, "..", "..")))
BIN = os.environ.get("OBSCURA_BIN", os.path.join(SOURCE, "build", "lib", "Obscura", "cli-modules"))
SHARED = os.environ.get("OBSCURA_SHARED", os.path.normpath(os.path.join(SOURCE, "..", "shared")))
TMP = os.environ.get("OBSCURA_TEST_TMP", tempfile.gettempdir())
DATA = os.path.join(SOURCE, "Testing", "Data")
MODULES = os.path.join(SOURCE, "Resources", "Modules")
CLI_SOURCES = os.path.join(SOURCE, "Widgets", "CLI")
XSD_COPY = os.path.join(DATA, "ModuleDescription.xsd")
XSD_SHARED = os.path.join(SHARED, "schemas", "ModuleDescription.xsd")

METADATA = ["category", "title", "description", "version", "documentation-url", "license", "contributor"]
NON_EMPTY_METADATA = ["category", "title", "description", "version"]
FILE_KINDS = {"file", "directory", "image", "transform", "geometry", "table", "measurement", "pointfile"}
# Flags obscura::Module gives every module; a module's own parameter must not take one of them.
COMMON_FLAGS = {"xml", "echo", "help", "returnparameterfile", "processinformationaddress", "threads"}
OUTPUT_EXTENSIONS = {"image": ".nrrd", "transform": ".tfm", "table": ".csv", "geometry": ".vtk",
                     "measurement": ".csv", "pointfile": ".fcsv", "file": ".txt"}

PROGRESS_START = re.compile(r"<filter-start><filter-name>(.*?)</filter-name>"
                            r"(?:<filter-comment>.*?</filter-comment>)?</filter-start>")
PROGRESS_VALUE = re.compile(r"<filter-progress>([-+0-9.eE]+)</filter-progress>")
PROGRESS_END = re.compile(r"<filter-end><filter-name>(.*?)</filter-name>"
                          r"(?:<filter-time>[0-9.eE+-]+</filter-time>)?</filter-end>")

# The generated test volume: a bright sphere in a dim box, on a deliberately anisotropic, offset grid.
VOLUME_SIZE = (16, 16, 16)
VOLUME_SPACING = (0.5, 0.75, 1.25)
VOLUME_ORIGIN = (-4.0, 2.0, 10.0)


def volume_values():
    """Voxel values in file order (x fastest): 100 inside a sphere of radius 5 voxels, else 10 + z."""
    values = []
    nx, ny, nz = VOLUME_SIZE
    for z in range(nz):
        for y in range(ny):
            for x in range(nx):
                inside = (x - 7.5) ** 2 + (y - 7.5) ** 2 + (z - 7.5) ** 2 <= 25.0
                values.append(100.0 if inside else 10.0 + z)
    return values


def write_test_volume(path):
    """A MetaImage .mha (header + little-endian float32), written with the standard library only."""
    values = volume_values()
    header = "\n".join([
        "ObjectType = Image", "NDims = 3", "BinaryData = True", "BinaryDataByteOrderMSB = False",
        "CompressedData = False", "TransformMatrix = 1 0 0 0 1 0 0 0 1",
        "Offset = " + " ".join(repr(v) for v in VOLUME_ORIGIN), "CenterOfRotation = 0 0 0",
        "AnatomicalOrientation = RAI", "ElementSpacing = " + " ".join(repr(v) for v in VOLUME_SPACING),
        "DimSize = " + " ".join(str(v) for v in VOLUME_SIZE), "ElementType = MET_FLOAT",
        "ElementDataFile = LOCAL", ""])
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(struct.pack("<%df" % len(values), *values))


class Parameter:
    """One parameter of a module description, as a host reads it."""

    def __init__(self, element):
        self.tag = element.tag
        text = lambda name: (element.findtext(name) or "").strip()
        self.name = text("name")
        self.flag = text("flag").lstrip("-")
        self.longflag = text("longflag").lstrip("-")
        self.index = int(text("index")) if text("index") else None
        self.channel = text("channel") or "input"
        self.default = element.findtext("default")
        self.elements = [e.text or "" for e in element.findall("element")]
        constraints = element.find("constraints")
        self.minimum = self.maximum = None
        if constraints is not None:
            self.minimum = float(constraints.findtext("minimum"))
            self.maximum = float(constraints.findtext("maximum"))
        self.extensions = [e.strip() for e in element.get("fileExtensions", "").split(",") if e.strip()]

    @property
    def is_file(self):
        return self.tag in FILE_KINDS

    @property
    def option(self):
        """The command-line switch a host passes, or None for a positional parameter."""
        if self.longflag:
            return "--" + self.longflag
        if self.flag:
            return "-" + self.flag
        return None

    def sample_value(self):
        """A value of the right type for a parameter with nothing better (only for --echo checks); a vector gets
        three components, the common case (a direction, a colour): a fixture gives any other length."""
        if self.elements:
            return self.elements[0]
        if self.tag.startswith("integer"):
            value = str(int(self.minimum)) if self.minimum is not None else "1"
        elif self.tag.startswith(("float", "double")):
            value = repr(self.minimum) if self.minimum is not None else "0.5"
        elif self.tag.startswith("region"):
            return "0,0,0,1,1,1"
        elif self.tag.startswith("point"):
            return "0,0,0"
        else:
            value = "x"
        return ",".join([value] * 3) if self.tag.endswith("-vector") else value


class Module:
    """A module's description, fixtures and executable."""

    def __init__(self, name):
        self.name = name
        self.xml_path = os.path.join(MODULES, name + ".xml")
        self.executable = os.path.join(BIN, name)
        self.root = ET.parse(self.xml_path).getroot()
        self.parameters = [Parameter(p) for group in self.root.findall("parameters") for p in group
                           if p.tag not in ("label", "description")]
        fixture_path = os.path.join(DATA, name + ".fixtures.json")
        self.fixtures = {}
        if os.path.exists(fixture_path):
            with open(fixture_path) as f:
                self.fixtures = json.load(f)
        self.timeout = self.fixtures.get("timeout", 120)

    @property
    def return_parameters(self):
        declared = [p.name for p in self.parameters if not p.is_file and p.channel == "output"]
        return declared + [n for n in self.fixtures.get("returnParameters", []) if n not in declared]

    def fixture(self, parameter, places):
        """The fixture value of a parameter as command-line text, or None when there is none."""
        values = self.fixtures.get("parameters", {})
        if parameter.name not in values:
            return None
        value = values[parameter.name]
        if isinstance(value, bool):
            return value
        if isinstance(value, list):
            value = ",".join(str(v) for v in value)
        return str(value).format(**places)


class Run:
    """A scratch directory, the command line a host builds there, and the result of running it."""

    def __init__(self, module, label):
        self.module = module
        self.dir = os.path.join(TMP, "host", module.name, label)
        shutil.rmtree(self.dir, ignore_errors=True)
        os.makedirs(self.dir)
        self.volume = os.path.join(self.dir, "volume.mha")
        write_test_volume(self.volume)
        self.places = {"data": DATA, "volume": self.volume, "tmp": self.dir, "shared": SHARED}
        self.return_file = os.path.join(self.dir, "returnparameters.txt")
        self.values = {}   # parameter name -> value passed (True for a boolean switch)
        self.outputs = []  # output file paths passed
        for p in module.parameters:
            value = self.host_value(p)
            if value is not None and value is not False:
                self.values[p.name] = value

    def host_value(self, p):
        fixture = self.module.fixture(p, self.places)
        if fixture is not None:
            value = fixture
        elif p.channel == "output" and not p.is_file:
            return None  # a return parameter: the module sets it
        elif p.channel == "output":
            ext = p.extensions[0] if p.extensions else OUTPUT_EXTENSIONS.get(p.tag, "")
            value = os.path.join(self.dir, "out_" + p.name + ("" if p.tag == "directory" else ext))
            if p.tag == "directory":
                os.makedirs(value)
        elif p.tag == "image":
            value = self.volume
        elif p.tag == "boolean":
            value = (p.default or "false").strip().lower() == "true"
        elif p.default is not None and p.default.strip():
            value = p.default.strip()  # a host passes every parameter that has a value
        elif p.elements:
            value = p.elements[0]
        else:
            return None
        if p.channel == "output" and p.is_file and p.tag != "directory":
            self.outputs.append(value)
        return value

    def arguments(self, values=None, positional_only=False):
        """Positional parameters by index, then `--longflag value` (a bare switch for a true boolean)."""
        values = self.values if values is None else values
        indexed = sorted((p for p in self.module.parameters if p.index is not None), key=lambda p: p.index)
        while indexed and indexed[-1].name not in values:
            indexed.pop()  # trailing optional positionals may be left out, the others may not
        for p in indexed:
            if p.name not in values:
                raise AssertionError("%s: positional parameter %s has no value a host could pass; give one in %s"
                                     % (self.module.name, p.name,
                                        os.path.join(DATA, self.module.name + ".fixtures.json")))
        args = [values[p.name] for p in indexed]
        if not positional_only:
            for p in self.module.parameters:
                if p.index is None and p.option and p.name in values:
                    args += [p.option] if values[p.name] is True else [p.option, values[p.name]]
        return args + ["--returnparameterfile", self.return_file]

    def run(self, args):
        self.process = subprocess.run([self.module.executable] + args, capture_output=True, text=True,
                                      timeout=self.module.timeout, cwd=self.dir)
        return self.process

    def return_values(self):
        values = {}
        with open(self.return_file) as f:
            for line in f:
                name, separator, value = line.rstrip("\n").partition(" = ")
                if separator:
                    values[name] = value
        return values

    def describe(self):
        p = self.process
        return "%s %s\nexit %d\nstderr:\n%s" % (self.module.name, " ".join(p.args[1:]), p.returncode, p.stderr)


def discover():
    """(names of built modules, problems): descriptions and executables must come in pairs."""
    names = sorted(os.path.splitext(f)[0] for f in os.listdir(MODULES) if f.endswith(".xml")) \
        if os.path.isdir(MODULES) else []
    built = [n for n in names if os.access(os.path.join(BIN, n), os.X_OK)]
    problems = []
    if built:
        problems += ["%s has no executable %s" % (os.path.join(MODULES, n + ".xml"), os.path.join(BIN, n))
                     for n in names if n not in built]
    if os.path.isdir(BIN):
        for exe in sorted(os.listdir(BIN)):
            if exe.startswith("Obscura") and os.path.exists(os.path.join(CLI_SOURCES, exe + ".cxx")) \
                    and exe not in names:
                problems.append("%s has no description %s" % (exe, os.path.join(MODULES, exe + ".xml")))
    return built, problems


BUILT, PROBLEMS = discover()


class DescriptionsAndExecutablesTest(unittest.TestCase):
    def test_every_module_is_complete(self):
        if not BUILT and not PROBLEMS:
            self.skipTest("no module is built in %s yet" % BIN)
        self.assertEqual(PROBLEMS, [])

    def test_schema_copy_is_the_shared_schema(self):
        if not os.path.exists(XSD_SHARED):
            self.skipTest("no %s" % XSD_SHARED)
        with open(XSD_COPY, "rb") as copy, open(XSD_SHARED, "rb") as shared:
            self.assertEqual(copy.read(), shared.read(), "%s is out of date" % XSD_COPY)


class ModuleHostTest:
    """The checks for one module; a unittest.TestCase per built module is made from it below."""
    module_name = None

    @classmethod
    def setUpClass(cls):
        cls.module = Module(cls.module_name)

    # --- the description ------------------------------------------------------------------------------------

    def test_xml_is_the_description_file(self):
        p = subprocess.run([self.module.executable, "--xml"], capture_output=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr)
        with open(self.module.xml_path, "rb") as f:
            self.assertEqual(p.stdout, f.read())

    def test_xml_validates_against_the_schema(self):
        xmllint = shutil.which("xmllint")
        self.assertIsNotNone(xmllint, "xmllint is needed (Debian libxml2-utils)")
        schema = XSD_SHARED if os.path.exists(XSD_SHARED) else XSD_COPY
        xml = subprocess.run([self.module.executable, "--xml"], capture_output=True, timeout=60).stdout
        p = subprocess.run([xmllint, "--noout", "--schema", schema, "-"], input=xml, capture_output=True)
        self.assertEqual(p.returncode, 0, p.stderr.decode())

    def test_metadata(self):
        for tag in METADATA:
            self.assertIsNotNone(self.module.root.find(tag), "no <%s>" % tag)
        for tag in NON_EMPTY_METADATA:
            self.assertTrue((self.module.root.findtext(tag) or "").strip(), "empty <%s>" % tag)

    def test_parameters_are_consistent(self):
        parameters = self.module.parameters
        names = [p.name for p in parameters]
        self.assertTrue(all(re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", n) for n in names), names)
        self.assertEqual(len(names), len(set(names)), "duplicate names")
        flags = [p.longflag for p in parameters if p.longflag] + [p.flag for p in parameters if p.flag]
        self.assertEqual(len(flags), len(set(flags)), "duplicate flags")
        self.assertFalse(COMMON_FLAGS & set(flags), "a flag obscura::Module already defines")
        self.assertTrue(all(len(p.flag) == 1 for p in parameters if p.flag), "a flag is one character")
        indices = sorted(p.index for p in parameters if p.index is not None)
        self.assertEqual(indices, list(range(len(indices))), "indices are 0..n-1")
        for p in parameters:
            self.assertTrue(p.index is not None or p.option or (p.channel == "output" and not p.is_file),
                            "%s can be passed neither by index nor by flag" % p.name)
            if p.elements and p.default is not None:
                self.assertIn(p.default.strip(), p.elements, "%s: default not an element" % p.name)
            if p.minimum is not None and p.default and p.default.strip():
                self.assertTrue(p.minimum <= float(p.default) <= p.maximum, "%s: default outside" % p.name)

    # --- running it as a host does --------------------------------------------------------------------------

    def test_host_run(self):
        run = Run(self.module, "host")
        p = run.run(run.arguments())
        self.assertEqual(p.returncode, 0, run.describe())
        for output in run.outputs:
            self.assertTrue(os.path.isfile(output) and os.path.getsize(output) > 0, "no output %s" % output)
        returned = run.return_values()
        for name in self.module.return_parameters:
            self.assertIn(name, returned, "return parameter %s missing" % name)
            self.assertTrue(returned[name].strip(), "return parameter %s empty" % name)
        self.check_progress(p.stdout)

    def check_progress(self, stdout):
        """Every <filter-...> line is well formed, values lie in [0,1] and never go back within a stage."""
        stage, last = None, 0.0
        for line in stdout.splitlines():
            if "<filter-" not in line:
                continue
            start, value, end = (r.fullmatch(line.strip()) for r in (PROGRESS_START, PROGRESS_VALUE, PROGRESS_END))
            self.assertTrue(start or value or end, "malformed progress line %r" % line)
            if start:
                stage, last = start.group(1), 0.0
            elif value:
                v = float(value.group(1))
                self.assertTrue(0.0 <= v <= 1.0 and not math.isnan(v), "progress %r outside [0,1]" % line)
                self.assertGreaterEqual(v, last, "progress went back in %s" % stage)
                last = v
            else:
                self.assertEqual(end.group(1), stage, "filter-end does not close the running stage")
                stage = None
        self.assertIsNone(stage, "stage %s never ended" % stage)

    def test_each_flag_is_accepted(self):
        slow = self.module.fixtures.get("slow", False)
        for p in self.module.parameters:
            if not p.option or (p.channel == "output" and not p.is_file):
                continue
            with self.subTest(flag=p.option):
                run = Run(self.module, "flag_" + p.name)
                minimal = {n: v for n, v in run.values.items()
                           if any(q.name == n and q.index is not None for q in self.module.parameters)}
                value = run.values.get(p.name)
                if value is None:
                    # Nothing a host would pass: check the parser takes it, without running.
                    args = run.arguments(dict(minimal, **{p.name: True if p.tag == "boolean"
                                                          else p.sample_value()}))
                    proc = run.run(args + ["--echo"])
                else:
                    args = run.arguments(dict(minimal, **{p.name: value}))
                    proc = run.run(args + (["--echo"] if slow else []))
                self.assertEqual(proc.returncode, 0, run.describe())

    def test_an_enumeration_takes_its_elements_and_nothing_else(self):
        """A <string-enumeration> parses each of its elements (--echo) and refuses any other text before running:
        exit 2 and one line naming the flag and every element."""
        run = Run(self.module, "enumeration")
        minimal = {p.name: run.values[p.name] for p in self.module.parameters
                   if p.index is not None and p.name in run.values}
        for p in self.module.parameters:
            if p.tag != "string-enumeration" or not p.option:
                continue
            with self.subTest(flag=p.option):
                for element in p.elements:
                    proc = run.run(run.arguments(dict(minimal, **{p.name: element})) + ["--echo"])
                    self.assertEqual(proc.returncode, 0, run.describe())
                wrong = "no-" + p.name
                proc = run.run(run.arguments(dict(minimal, **{p.name: wrong})))
                names = ", ".join(p.elements[:-1]) + " or " + p.elements[-1]
                self.assertEqual(proc.returncode, 2, run.describe())
                self.assertEqual(proc.stderr, "%s: error: command line: %s must be %s, not '%s'\n"
                                 % (self.module.name, p.option, names, wrong))

    # --- the command line is the description -------------------------------------------------------------

    def test_every_parameter_is_on_the_command_line(self):
        """obscura::Module builds the command line from the description: each parameter parses (checked with
        --echo, which parses and exits without running), with its default or, without one, a sample value."""
        run = Run(self.module, "echo")
        minimal = {p.name: run.values[p.name] for p in self.module.parameters
                   if p.index is not None and p.name in run.values}
        proc = run.run(run.arguments(minimal) + ["--echo"])
        self.assertEqual(proc.returncode, 0, run.describe())
        for p in self.module.parameters:
            if p.index is not None or not p.option or (p.channel == "output" and not p.is_file):
                continue
            with self.subTest(flag=p.option):
                if p.tag == "boolean":
                    value = True
                elif p.default is not None and p.default.strip():
                    value = p.default.strip()
                else:
                    value = p.sample_value()
                proc = run.run(run.arguments(dict(minimal, **{p.name: value})) + ["--echo"])
                self.assertEqual(proc.returncode, 0, run.describe())

    def test_every_option_is_described(self):
        """Every option --help lists is a parameter of the description (an indexed one may also take its name as a
        long flag) or one of those obscura::Module gives every module; the positionals are the indexed parameters,
        in index order."""
        p = subprocess.run([self.module.executable, "--help"], capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr)
        described = {"h"} | COMMON_FLAGS
        for q in self.module.parameters:
            described |= {f for f in (q.flag, q.longflag) if f}
            if q.index is not None:
                described.add(q.name)
        listed = set()
        # CLI11 writes a name two spaces in and a description it moves to a line of its own further in.
        for names in re.findall(r"^  (-\S+)", p.stdout, re.M):
            listed |= {n.lstrip("-") for n in names.split(",") if n.startswith("-")}
        self.assertTrue(listed, "no option in --help:\n" + p.stdout)
        self.assertEqual(sorted(listed - described), [], "options --help lists that the description lacks")
        section = re.search(r"^POSITIONALS:\n((?: +\S.*\n)*)", p.stdout, re.M | re.I)
        positionals = re.findall(r"^  (\S+)", section.group(1), re.M) if section else []
        indexed = [q.name for q in sorted((q for q in self.module.parameters if q.index is not None),
                                          key=lambda q: q.index)]
        self.assertEqual(positionals, indexed, p.stdout)

    def test_unknown_flag_is_a_usage_error(self):
        run = Run(self.module, "unknown")
        p = run.run(run.arguments(positional_only=True) + ["--obscura-no-such-flag"])
        self.assertEqual(p.returncode, 2, run.describe())
        self.assert_one_error_line(p.stderr)

    def test_missing_input_fails_cleanly(self):
        run = Run(self.module, "missing")
        inputs = [p for p in self.module.parameters
                  if p.is_file and p.tag != "directory" and p.channel == "input" and p.name in run.values]
        if not inputs:
            self.skipTest("no input file")
        for p in inputs:
            with self.subTest(input=p.name):
                for output in run.outputs:
                    self.assertFalse(os.path.exists(output))
                missing = os.path.join(run.dir, "missing_" + p.name + ".nrrd")
                proc = run.run(run.arguments(dict(run.values, **{p.name: missing})))
                self.assertNotEqual(proc.returncode, 0, run.describe())
                self.assert_one_error_line(proc.stderr)
                self.assertIn(missing, proc.stderr)
                for output in run.outputs:
                    self.assertFalse(os.path.exists(output), "%s left behind" % output)
                self.assertFalse(os.path.exists(run.return_file), "return parameters of a failed run")

    def assert_one_error_line(self, stderr):
        lines = stderr.splitlines()
        self.assertEqual(len(lines), 1, stderr)
        self.assertTrue(lines[0].startswith(self.module.name + ": error: "), stderr)


for _name in BUILT:
    globals()["Test" + _name] = type("Test" + _name, (ModuleHostTest, unittest.TestCase), {"module_name": _name})


@unittest.skipUnless("ObscuraVolumeInfo" in BUILT, "ObscuraVolumeInfo is not built")
class VolumeInfoTest(unittest.TestCase):
    """ObscuraVolumeInfo's numbers against the generated volume, whose statistics are known exactly."""

    def info(self, label, *extra):
        run = Run(Module("ObscuraVolumeInfo"), label)
        p = run.run([run.volume] + list(extra) + ["--returnparameterfile", run.return_file])
        self.assertEqual(p.returncode, 0, run.describe())
        return run, run.return_values()

    def test_statistics(self):
        _, values = self.info("statistics")
        voxels = volume_values()  # exact in float32 and their sum exact in double
        self.assertEqual(values["dimensions"], "16,16,16")
        self.assertEqual([float(v) for v in values["spacing"].split(",")], list(VOLUME_SPACING))
        self.assertEqual([float(v) for v in values["origin"].split(",")], list(VOLUME_ORIGIN))
        self.assertEqual(float(values["minimum"]), min(voxels))
        self.assertEqual(float(values["maximum"]), max(voxels))
        self.assertEqual(float(values["mean"]), sum(voxels) / len(voxels))

    def test_conversion_keeps_geometry_and_values(self):
        run, values = self.info("convert", "--outputVolume", "converted.nrrd")
        converted = os.path.join(run.dir, "converted.nrrd")
        p = subprocess.run([run.module.executable, converted, "--returnparameterfile", run.return_file],
                           capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(run.return_values(), values)

    def test_threads_do_not_change_results(self):
        results = [self.info("threads%d" % n, "--threads", str(n))[1] for n in (1, 2, 5)]
        # Every module reports the thread count it ran with; all else must be identical.
        self.assertEqual([r.pop("threads") for r in results], ["1", "2", "5"])
        self.assertEqual(results[0], results[1])
        self.assertEqual(results[0], results[2])

    def test_refuses_to_overwrite_its_input(self):
        run = Run(Module("ObscuraVolumeInfo"), "overwrite")
        with open(run.volume, "rb") as f:
            before = f.read()
        p = run.run([run.volume, run.volume])
        self.assertEqual(p.returncode, 1, run.describe())
        self.assertEqual(len(p.stderr.splitlines()), 1, p.stderr)
        with open(run.volume, "rb") as f:
            self.assertEqual(f.read(), before)


if __name__ == "__main__":
    unittest.main()
