"""The hard-case suite at reduced size, at order 1 and 2 (issue 9): positivity, finiteness, mass, rest."""
from __future__ import annotations

from pathlib import Path

import pytest

from savage_hutter.hard_cases import load_cases, run_case

CASES = Path(__file__).resolve().parents[1] / "experiments" / "hard_cases" / "cases.toml"
BASE, ENTRIES = load_cases(CASES)
KNOWN_FAILURES = {
    # 2D, first order: thin cells (h ~ 1e-3 m) at the upslope toe of the deposit against the wall keep a few cm/s
    # (0.074 m/s at the reduced size) while they drain into it; HLL's pressure of the held cells beside them nearly
    # balances their gravity. Second order comes to rest. Rules tried and why they fail: docs/solver2d.md,
    # "deposit creep". Open in issue 9. (stop_on_runout_2d at order 1 comes to rest since the 2D slope break
    # keeps the tangent speed, `[model] slope_break = "keep_speed"`.)
    ("wall_impact_2d", 1): "2D first-order deposit toe keeps a few cm/s",
}


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("case", ENTRIES, ids=[c["name"] for c in ENTRIES])
def test_hard_case(case, order, request):
    if order not in case["orders"]:
        pytest.skip(f"{case['name']} has one scheme (orders {case['orders']})")
    reason = KNOWN_FAILURES.get((case["name"], order))
    if reason:
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))
    result = run_case(BASE, case, order, quick=True)
    assert result.ok, result.problems
