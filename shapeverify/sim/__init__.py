"""Simulation of robot teams: the law's rates for a whole team and its integration.

- :mod:`.simulate` — the entry point (:func:`.simulate.simulate`) and the CasADi backend
  (RK4 or CVODES over the team function);
- :mod:`.fastsim` — the ``c`` backend: the generated controller plus the generated team
  integrator (``codegen/backends/c/templates/team.c.j2``), compiled, cached and verified;
- :mod:`.teams` — one team-rates object per law (Eqs. (4.3), (4.8), (5.3), the hybrid
  controller of Fig. 4.13, user laws), and the neighbour search;
- :mod:`.team` — what both backends share: the result record, start checks, assumption
  warnings, the energy of Eq. (5.8) and the other metrics;
- :mod:`.vehicles` — carrying the point-robot law onto unicycles (Sec. 2.1.2).
"""
