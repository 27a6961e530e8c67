"""Radio-map exploration planners (Sec. 3.1 of the seed, Algorithms 1-3).

A separate package on purpose: graphs and optimisation (networkx, cvxpy,
solvers), with no sympy or CasADi.  The planners themselves are the subject of
a later issue; this package is the place they live.
"""
