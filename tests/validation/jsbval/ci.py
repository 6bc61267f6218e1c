"""Reduced validation for CI (≤ 6 flights, well under 3 minutes) against the committed profile.

Each flight passes when its control is good (mean |EAS error| ≤ 1 m/s, mean |bank error| ≤ 0.25°,
|sideslip| ≤ 1.5°) and its end-point error is within the bar's maximum (4 % of the simulated
ground distance); the median over the flights must also meet the bar's 2 %. Prints
`validation: N passed, M failed` last and exits non-zero on a failure.

Known model gaps are strict expected failures: a check in `KNOWN_GAP` that misses the bar is
reported `XFAIL` with its reason and does not fail the run; one that meets the bar is reported
`XPASS` and fails the run, so the entry is removed once the model is fixed. There are none since
the corrected model charges speed changes and wind shear as height (docs/validation.md, findings
4 and 5).
Control quality is never excused: a poorly controlled flight is a harness defect.
"""

import sys
import time

from .campaign import BAR_MAX_PCT, BAR_MEDIAN_PCT, BAR_MODEL, line, run, stats
from .cases import ci_cases

MEDIAN = "median over the CI flights"

KNOWN_GAP: dict[str, str] = {}


def verdict(name: str, meets_bar: bool) -> tuple[str, int, int, int]:
    """(label, passed, failed, xfailed) for one check, honouring strict expected failures."""
    if name in KNOWN_GAP:
        if meets_bar:
            return "XPASS (remove from KNOWN_GAP)", 0, 1, 0
        return f"XFAIL ({KNOWN_GAP[name]})", 0, 0, 1
    return ("PASS", 1, 0, 0) if meets_bar else ("FAIL", 0, 1, 0)


def main() -> int:
    """Run the CI subset; return the process exit status."""
    t0 = time.monotonic()
    passed = failed = xfailed = 0
    rows = run(ci_cases())
    for row in rows:
        if not row.control_ok:
            label, p, f, x = "FAIL (control quality)", 0, 1, 0
        else:
            label, p, f, x = verdict(row.result.case.name, row.cmp[BAR_MODEL].error_pct <= BAR_MAX_PCT)
        print(f"{label} {line(row)}")
        passed, failed, xfailed = passed + p, failed + f, xfailed + x
    s = stats(rows, BAR_MODEL)
    label, p, f, x = verdict(MEDIAN, s.median_pct <= BAR_MEDIAN_PCT)
    print(f"{label} median error {s.median_pct:.2f} % (bar {BAR_MEDIAN_PCT} %), "
          f"max {s.max_pct:.2f} % (bar {BAR_MAX_PCT} %), {time.monotonic() - t0:.1f} s")
    passed, failed, xfailed = passed + p, failed + f, xfailed + x
    print(f"validation: {xfailed} expected failures (known model gaps)")
    print(f"validation: {passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
