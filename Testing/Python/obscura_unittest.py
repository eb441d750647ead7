# SPDX-License-Identifier: BSD-3-Clause
"""Runs one test file's unittest methods once and records each method's outcome, so that ctest can show every method,
a skip as a skip, without running a file's (often costly) class set-up once per method.

  obscura_unittest.py run MODULE RESULTS.json   run MODULE's tests verbosely; write {test id: outcome}; exit 0 when
                                                 none failed (77 when every one was skipped), 1 otherwise
  obscura_unittest.py check RESULTS.json ID      exit 0 when test ID passed, 77 when it was skipped (reason printed),
                                                 1 when it failed, erred or did not run
"""
import json
import os
import sys
import unittest

SKIPPED = 77  # ctest's SKIP_RETURN_CODE for the per-method entries


class RecordingResult(unittest.TextTestResult):
    """unittest's verbose result, remembering each test's outcome by its id (module.Class.method)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.outcomes = {}

    def addSuccess(self, test):
        super().addSuccess(test)
        self.outcomes[test.id()] = "pass"

    def addFailure(self, test, err):
        super().addFailure(test, err)
        self.outcomes[test.id()] = "fail"

    def addError(self, test, err):
        super().addError(test, err)
        self.outcomes[test.id()] = "error"

    def addSkip(self, test, reason):
        super().addSkip(test, reason)
        self.outcomes[test.id()] = "skip: " + reason

    def addExpectedFailure(self, test, err):
        super().addExpectedFailure(test, err)
        self.outcomes[test.id()] = "pass"

    def addUnexpectedSuccess(self, test):
        super().addUnexpectedSuccess(test)
        self.outcomes[test.id()] = "fail"


def run(module, results):
    suite = unittest.defaultTestLoader.loadTestsFromName(module)
    runner = unittest.TextTestRunner(verbosity=2, resultclass=RecordingResult)
    result = runner.run(suite)
    # An error in a class set-up has no method id: every method of that class is then missing, which check reports.
    os.makedirs(os.path.dirname(os.path.abspath(results)), exist_ok=True)
    tmp = results + ".tmp"
    with open(tmp, "w") as f:
        json.dump(result.outcomes, f, indent=1, sort_keys=True)
    os.replace(tmp, results)
    if not result.wasSuccessful():
        return 1
    return SKIPPED if result.outcomes and all(o.startswith("skip") for o in result.outcomes.values()) else 0


def check(results, test_id):
    try:
        with open(results) as f:
            outcomes = json.load(f)
    except (OSError, ValueError) as e:
        print("%s: cannot read the file's results (%s)" % (results, e))
        return 1
    outcome = outcomes.get(test_id)
    print("%s: %s" % (test_id, outcome or "did not run (its class set-up failed, or the method is gone)"))
    if outcome == "pass":
        return 0
    if outcome and outcome.startswith("skip"):
        return SKIPPED
    return 1


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "run":
        sys.exit(run(sys.argv[2], sys.argv[3]))
    if len(sys.argv) == 4 and sys.argv[1] == "check":
        sys.exit(check(sys.argv[2], sys.argv[3]))
    sys.exit(__doc__)
