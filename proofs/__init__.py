"""The seed's claims, one module per section, each literal as printed and corrected.

* :mod:`shapeverify.proofs.ch4_navigation` — Sec. 4.2.2: φ of Eq. (4.2), ψ and ∇×ψ.
* :mod:`shapeverify.proofs.ch4_switching` — Secs. 4.2.3–4.2.4: σ₋, σ₊, N_i, T_i, N̄_i.
* :mod:`shapeverify.proofs.ch4_obstacle` — Sec. 4.2.4 / Prop. 4.3.1: the vorticity term.
* :mod:`shapeverify.proofs.ch4_stability` — Prop. 4.3.4: V̇ of Eqs. (4.9)–(4.10).
* :mod:`shapeverify.proofs.ch4_extension` — Sec. 4.5: φ̂ and ψ̂ of Eqs. (4.11)–(4.12).
* :mod:`shapeverify.proofs.ch4_statements` — Prop. 4.3.3 as a statement, composed from PROVED steps.
* :mod:`shapeverify.proofs.ch5_potentials` — Sec. 5.2.2: g_ij of Eqs. (5.4)–(5.5).
* :mod:`shapeverify.proofs.ch5_analysis` — Sec. 5.3: Lemma 5.3.1, Props. 5.3.2–5.3.3, (5.6),
  (5.10), (5.11).
* :mod:`shapeverify.proofs.ch5_statements` — Lemma 5.3.1 as a statement (REFUTED as printed by an
  exact
  equilibrium; its corrected reading PROVED).

:func:`shapeverify.proofs.ledger.all_claims` collects them in order.
"""
