"""Reports and figures: :mod:`.ledger` (the verification ledger as JSON, Markdown and
HTML from ``templates/``), :mod:`.vehicles` (point robots against unicycles and fixed-speed
vehicles), :mod:`.sim_plots` (trajectory figures and GIFs), :mod:`.gallery` and
:mod:`.figure_checks` (the seed's figures and their checks), :mod:`.plotting` (the
boundary and field figures), :mod:`.style` (the one figure style)."""
