"""Boundaries: sign of s − s0 inside/outside, φ on ∂S and ∂W, the modified φ̂."""

from __future__ import annotations

import re

import numpy as np
import pytest
import sympy as sp

from shapeverify.errors import ModelError
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import ShapeModel, gamma_hat, phi_hat

X, Y = bd.X, bd.Y

CASES = [
    (bd.circle((1, 2), 3), [(1, 2), (2, 2.5)], [(5, 2), (1, -2)]),
    (bd.ellipse((0, 0), 4, 2, 0.3), [(0, 0), (3, 0.5)], [(0, 3), (-5, 0)]),
    (bd.superellipse((0, 0), 7, 7, 2.5), [(0, 0), (6.5, 0), (4, 4)], [(7.5, 0), (6.5, 6.5)]),
    (bd.star(), [(0.5, 0), (20.5, 0), (0, 19.5)], [(21.5, 0), (0, 20.5), (25, 25)]),
    (bd.from_expression("r - 10 - 2*cos(3*theta)"), [(11.5, 0), (1, 1)], [(12.5, 0)]),
    (bd.from_expression("x**2/16 + y**2/4", level=1), [(3.9, 0)], [(4.1, 0)]),
    (
        bd.union([bd.circle((-10, 0), 3), bd.ellipse((10, 0), 4, 2)]),
        [(-10, 0), (11, 0.5)],
        [(0, 0), (-10, 3.5), (10, 2.5)],
    ),
]


@pytest.mark.parametrize("b,inside,outside", CASES, ids=[c[0].name for c in CASES])
def test_sign_inside_outside(b: bd.Boundary, inside: list, outside: list) -> None:
    for p in inside:
        assert b.inside(*p), f"{b.name}: {p} should be inside"
    for p in outside:
        assert not b.inside(*p), f"{b.name}: {p} should be outside"


@pytest.mark.parametrize("b", [c[0] for c in CASES], ids=[c[0].name for c in CASES])
def test_phi_zero_on_boundary_and_one_on_workspace_edge(b: bd.Boundary) -> None:
    ws = bd.Workspace.of(40)
    m = ShapeModel(b, ws)
    phi = m.numeric(m.phi)
    pts = b.sample_boundary(64)
    assert np.max(np.abs(b.gamma_numeric()(pts[:, 0], pts[:, 1]))) < 1e-9
    assert np.max(np.abs(phi(pts[:, 0], pts[:, 1]))) < 1e-12
    th = np.linspace(0, 2 * np.pi, 50)
    on_w = phi(40 * np.cos(th), 40 * np.sin(th))
    assert np.allclose(on_w, 1.0, atol=1e-12)
    # exact at a rational point of ∂W
    val = m.phi.subs({X: 24, Y: 32})
    assert sp.nsimplify(sp.N(val, 40)) == 1


def test_star_matches_printed_form() -> None:
    b = bd.star()
    r, th = sp.sqrt(X**2 + Y**2), sp.atan2(Y, X)
    printed = r - (20 + sp.sin(5 * th + sp.pi / 2))
    assert sp.simplify(b.gamma - printed) == 0
    assert b.s0 == 20


def test_bad_boundaries_are_refused() -> None:
    with pytest.raises(ModelError, match="radius"):
        bd.circle((0, 0), -1)
    with pytest.raises(ModelError, match=re.escape("a0 > |b0|")):
        bd.star(1, 2)
    with pytest.raises(ModelError, match="not negative near its centre"):
        bd.from_expression("10 - r")
    with pytest.raises(ModelError, match="at least two"):
        bd.union([bd.circle()])
    with pytest.raises(ModelError, match="outside the workspace"):
        bd.check_inside_workspace(bd.star(), bd.Workspace.of(15))


def test_curl_is_counter_clockwise_and_tangent() -> None:
    m = ShapeModel(bd.star(), bd.Workspace.of(50))
    u = m.numeric(-m.curl_psi())
    v = np.asarray(u(30.0, 0.0), dtype=float).ravel()
    assert v[1] > 0 and abs(v[0]) < abs(v[1])  # at (30, 0) CCW means +y
    cw = m.numeric(m.field_43(clockwise=True) + m.grad_phi())
    assert np.asarray(cw(30.0, 0.0), dtype=float).ravel()[1] < 0


def test_phi_hat_forms() -> None:
    b, ws = bd.star(), bd.Workspace.of(50)
    gh = gamma_hat(
        b, (sp.Integer(0), sp.Rational(47, 2)), sp.Integer(2), 50, sp.Rational(4, 5), 21, 12
    )
    lit = phi_hat(gh, ws.beta0, sp.Integer(2))
    cor = phi_hat(gh, ws.beta0, sp.Integer(2), corrected=True)
    pt = {X: 30, Y: 40}  # on ∂W
    assert sp.N(cor.subs(pt), 30) == pytest.approx(1.0, abs=1e-25)
    assert abs(float(sp.N(lit.subs(pt), 30)) - 1.0) > 0.1  # the printed form is not 1 on ∂W


def test_harmonic_union_is_the_soft_minimum_of_the_parts_length_forms() -> None:
    """f = γ² = 1/Σ ℓ_k⁻² exactly; zero on each part's ∂S, sign of the part inside; near a
    part ℓ_k is about the signed distance; far away the pull −∇f does not fade the way
    the saturated product's does (the reason Fig. 5.4(a) did not converge)."""
    parts = [bd.circle((-9, 0), 4), bd.ellipse((6, 6), 6, 3), bd.superellipse((5, -8), 4, 4, 2.5)]
    u = bd.union(parts)
    ells = [bd.part_length(p) for p in parts]
    q = {X: sp.Rational(31, 7), Y: sp.Rational(-17, 3)}
    f_exact = 1 / sum(1 / e**2 for e in ells)
    assert sp.N((u.gamma**2 - f_exact).subs(q), 50) == pytest.approx(0, abs=1e-45)
    g = u.gamma_numeric()
    for p, ell in zip(parts, ells, strict=True):
        pts = p.sample_boundary(48)
        assert np.max(np.abs(g(pts[:, 0], pts[:, 1]))) < 1e-9
        lam = sp.lambdify((X, Y), ell, "numpy")
        # ℓ is negative at the centre, and about the distance just outside the curve
        cx, cy = (float(c) for c in p.center)
        assert lam(cx + 1e-3, cy) < 0
        n = pts[0] - np.array([cx, cy])
        n /= np.linalg.norm(n)
        out = pts[0] + 0.05 * n
        assert 0.02 < lam(*out) < 0.1
    assert u.inside(-9, 1) and u.inside(6, 6) and u.inside(5, -8) and not u.inside(0, 0)
    # the pull at 20 from the nearest region: harmonic against saturated
    sat = bd.union(parts, form="saturated")
    far = (0.0, 30.0)

    def pull(b: bd.Boundary) -> float:
        f = b.gamma**2
        grad = [sp.lambdify((X, Y), sp.diff(f, v), "numpy")(*far) for v in (X, Y)]
        return float(np.hypot(*grad))

    assert pull(u) > 100 * pull(sat)
    with pytest.raises(ModelError, match="union form"):
        bd.union(parts, form="min")
