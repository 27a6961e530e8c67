"""The symbolic model: the only place a formula of the seed is written.

* :mod:`.boundaries` — the shape S (circle, ellipse, superellipse, the star of Ch. 4, a
  user's expression, unions) by its γ, and the workspace W with β0 = R0² − ‖q‖²;
* :mod:`.navigation` — φ of Eq. (4.2), ψ and ∇×ψ, σ± of Sec. 4.2.3, γ̂ and φ̂, ψ̂ of
  Eqs. (4.11)–(4.12);
* :mod:`.pair_terms` — d_ij, the pair term of Eqs. (4.4)–(4.5), the potentials of
  Eqs. (5.4)–(5.5), β_j of Eq. (4.8);
* :mod:`.hat` — controller II of Fig. 4.13: φ̂, ψ̂ about a failed robot, and the switch's
  "in close proximity of ∂S" test;
* :mod:`.vehicles` — the unicycle's offset-point map and its saturated inverse
  (Sec. 2.1.2).

Everything else is derived from these sympy expressions: the CasADi laws
(:mod:`shapeverify.user_law`, which every simulated law goes through as
data) and the C kernels (:mod:`shapeverify.codegen`) translate them, the
ledger (:mod:`proofs`) differentiates them, the numpy helpers lambdify them.
``tests/test_one_model.py`` fails when a proof module retypes one.
"""
