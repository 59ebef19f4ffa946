"""The printed summaries (closedchain.report): what they count is what the results hold."""

from __future__ import annotations

from dataclasses import replace

import pytest
from conftest import MODELS

import closedchain as cc
from closedchain.report import scan_text, stack_text
from closedchain.scan.stack import SliceAxis, SliceStack


@pytest.fixture(scope="module")
def rhombus() -> cc.ScanResult:
    mech = cc.load(MODELS / "four_bar" / "rhombus.toml")
    return cc.scan(mech)


def test_a_scan_prints_examples_of_each_set_and_counts_the_rest(rhombus):
    """With one example a set, three copies of a branch print one line and '... and 2
    more branches', three copies of a point one line and '... and 2 more points'; one
    copy more than shown says 'branch' and 'point'."""
    b, p = rhombus.singular_branches[0], rhombus.singular_points[0]
    kind = ", ".join(b.types) + (f" ({b.actuator_singularity})" if b.actuator_singularity
                                 else "")
    pkind = ", ".join(p.classification.types)
    text = scan_text(replace(rhombus, singular_branches=(b,) * 3, singular_points=(p,) * 3),
                     examples=1)
    assert text.count(f"  branch: {kind},") == 1
    assert f"  ... and 2 more branches: {kind} (all in scan.json)" in text
    assert text.count(f"  point: {pkind} at") == 1
    assert f"  ... and 2 more points: {pkind} (all in scan.json)" in text
    two = scan_text(replace(rhombus, singular_branches=(b,) * 2, singular_points=(p,) * 2),
                    examples=1)
    assert f"  ... and 1 more branch: {kind}" in two and f"  ... and 1 more point: {pkind}" in two
    assert "more" not in scan_text(rhombus, examples=0)


def test_a_stack_prints_each_failed_slice_with_its_error(rhombus):
    """A slice that could not be scanned is a line with its value and its error, not one
    that looks like a slice without singular sets."""
    stack = SliceStack(SliceAxis("j1", 0.25, 0.5, 2), (rhombus, "cannot assemble there"))
    lines = stack_text(stack).splitlines()
    assert lines[0] == "2 slices along j1 from 0.25 to 0.5"
    assert lines[1].startswith("  j1=0.25     configuration-space 3 points")
    assert lines[2] == "  j1=0.5      failed: cannot assemble there"
