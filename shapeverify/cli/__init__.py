"""The ``shapeverify`` command line (typer).

Commands
--------
``shapeverify shape show SCENARIO_OR_NAME -o FOLDER``
    Draw ∂S, ∂W, φ and the fields of Fig. 4.2.
``shapeverify scenario check FILE`` / ``shapeverify scenario list``
    Validate a scenario file (the seed's laws or a user law); list the shipped ones.
``shapeverify scenario as-data SCENARIO -o DIR``
    Write a scenario's built-in law as the equivalent user law (to start your own).
``shapeverify simulate SCENARIO_OR_MISSION -o DIR``
    Run a team (Eqs. (4.3), (4.8), (5.3), Fig. 4.13, a user law) or an Algorithm 4 mission.
``shapeverify figures``
    The seed's figures as scenarios, with their captions' checks → ``reports/figures.*``.
``shapeverify compare-vehicles SCENARIO``
    Point robots against unicycles and fixed-speed vehicles (Sec. 2.1.2).
``shapeverify falsify SCENARIO`` / ``shapeverify replay FILE``
    Seeded randomised campaigns against Props. 4.3.1–4.3.5 / 5.3.x; replay a counterexample.
``shapeverify prove``
    Run the seed's claims ledger and write ``reports/verification.{json,md,html}``.
``shapeverify check CLAIMS.toml``
    Verify a user's claims.
``shapeverify codegen SCENARIO -o DIR``
    Emit the C99 library of one robot's controller, and check it (host, Cortex-M4F, QEMU).
``shapeverify plan solve|check|compare|sweep``
    Radio-map exploration (Sec. 3.1): exact plans, independent plan checks, comparisons.

Shell completion: ``shapeverify --install-completion`` (bash, zsh, fish, PowerShell).

Layout: :mod:`.common` holds the typer application, the sub-apps, logging and the error
exit; one module per command group registers its commands on them — :mod:`.shape`
(shape, scenario), :mod:`.sim` (simulate, figures, compare-vehicles, falsify, replay),
:mod:`.verify` (prove, check), :mod:`.ccode` (codegen) and :mod:`.plan` (plan ...).
Importing this package imports them all, then routes every command's refused input to one
clear line on stderr and exit code 2.
"""

from __future__ import annotations

from importlib import import_module

from .common import app, console, guarded, main, plan_app, scenario_app, shape_app

# each command module registers its commands on the apps; imported in this order so that
# `shapeverify --help` lists them as before (simulate … check, codegen, shape, scenario, plan)
for _name in ("sim", "verify", "ccode", "shape", "plan", "examples"):
    import_module(f".{_name}", __name__)

for _typer in (app, shape_app, scenario_app, plan_app):
    for _cmd in _typer.registered_commands:
        if _cmd.callback is not None:
            _cmd.callback = guarded(_cmd.callback)

__all__ = ["app", "console", "main"]
