"""Detection helpers: the vectorised joint values of branch samples."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import MODELS

import closedchain as cc
from closedchain.assembly import assemble_nominal
from closedchain.scan.detect import values_of_rows


@pytest.mark.parametrize("spec", ["five_bar/five_bar.toml", "three_rpr/three_rpr.toml",
                                  "four_bar/crank_rocker.toml", "slider_crank/slider_crank.toml"])
def test_values_of_rows_is_q_to_values(spec):
    """The same dicts, to the bit, as Mechanism.q_to_values row by row (angles wrapped into
    the limits, continuous angles into (-π, π], including at ±π and at the limits)."""
    mech = cc.load(MODELS / spec)
    rng = np.random.default_rng(0)
    q0 = assemble_nominal(mech).q
    Q = [mech.integrate(q0, 4 * rng.normal(size=mech.nv)) for _ in range(200)]
    for j in mech.joints:  # a joint exactly at ±π, and at its limits
        for x in (math.pi, -math.pi, j.lower, j.upper, j.lower - 2 * math.pi):
            if not math.isfinite(x):
                continue
            q = q0.copy()
            if j.kind == "continuous":
                q[j.idx_q:j.idx_q + 2] = math.cos(x), math.sin(x)
            else:
                q[j.idx_q] = x
            Q.append(q)
    Q = np.array(Q)
    assert values_of_rows(mech, Q) == tuple(mech.q_to_values(q) for q in Q)


@pytest.mark.parametrize("spec", ["five_bar/five_bar.toml", "three_rpr/three_rpr.toml"])
def test_cover_manipulability_is_the_classifiers_volume(spec):
    """The scan's per-sample volume (|det B| / |det A| from the determinants it keeps)
    against classify's (the proper values of J G⁻¹ Jᵀ, Park & Kim eq. 4), at regular
    configurations."""
    from closedchain.assembly import assemble
    from closedchain.classify import classify_arrays
    from closedchain.scan.detect import sigmas

    mech = cc.load(MODELS / spec)
    g = cc.generic_ranks(mech)
    rng = np.random.default_rng(4)
    Q = np.array([r.q for r in (assemble(mech, mech.random_configuration(rng))
                                for _ in range(30)) if r.is_closed()])
    a = classify_arrays(mech, Q, g)
    regular = ~a.singular
    assert regular.sum() >= 10
    vol = sigmas(mech, g, Q, None)["manipulability"]
    np.testing.assert_allclose(vol[regular], a.volume[regular], rtol=1e-8)
