"""The CLI end to end (typer's runner, real files)."""

from __future__ import annotations

from pathlib import Path

from PIL import Image
from typer.testing import CliRunner

from shapeverify.cli import app

runner = CliRunner()


def test_shape_show_draws_the_seed_star(tmp_path: Path) -> None:
    # -o is a folder, as everywhere; the image is named after the scenario
    res = runner.invoke(app, ["shape", "show", "seed_star", "-o", str(tmp_path / "figs")])
    assert res.exit_code == 0, res.output
    (out,) = (tmp_path / "figs").glob("*.png")
    img = Image.open(out)
    assert img.size[0] > 800 and img.size[1] > 800
    # not blank: many distinct colours
    assert len(img.convert("RGB").getcolors(maxcolors=10**6) or []) > 500


def test_scenario_check_ok_and_bad(tmp_path: Path) -> None:
    res = runner.invoke(app, ["scenario", "check", "fig4_8"])
    assert res.exit_code == 0, res.output
    assert "OK" in res.output and "assumed" in res.output
    bad = tmp_path / "bad.toml"
    bad.write_text("format = 1\n[meta]\nname='x'\n")
    res = runner.invoke(app, ["scenario", "check", str(bad)])
    assert res.exit_code == 2
    assert "boundary: required key is missing" in res.output


def test_strict_exit_codes(tmp_path) -> None:
    """#23: --strict turns a safety event into exit 1; without one the exit is 0."""
    from typer.testing import CliRunner

    from shapeverify.cli import app

    r = CliRunner()
    bad = r.invoke(app, ["simulate", "fig4_10", "-o", str(tmp_path / "a"), "--strict"])
    assert bad.exit_code == 1 and "SAFETY" in bad.output
    loose = r.invoke(app, ["simulate", "fig4_10", "-o", str(tmp_path / "b")])
    assert loose.exit_code == 0
    ok = r.invoke(app, ["simulate", "fig4_8", "-o", str(tmp_path / "c"), "--t-final", "5",
                        "--strict"])  # fmt: skip
    assert ok.exit_code == 0, ok.output


def test_shell_completion_completes_commands():
    """``shapeverify --install-completion`` exists; the completion protocol answers."""
    import os
    import shutil
    import subprocess

    exe = shutil.which("shapeverify")
    assert exe is not None
    env = dict(os.environ, _SHAPEVERIFY_COMPLETE="complete_bash",
               COMP_WORDS="shapeverify pl", COMP_CWORD="1")  # fmt: skip
    out = subprocess.run([exe], env=env, capture_output=True, text=True, timeout=120)
    assert out.stdout.split() == ["plan"]
    # the shell named, not detected from the parent processes (typer detects it with
    # shellingham otherwise, which fails when the tests run under no shell at all)
    named = dict(os.environ, _TYPER_COMPLETE_TEST_DISABLE_SHELL_DETECTION="1")
    show = subprocess.run([exe, "--show-completion", "bash"], capture_output=True, text=True,
                          timeout=120, env=named)  # fmt: skip
    assert "_shapeverify_completion" in show.stdout


def test_verbose_and_quiet(tmp_path: Path) -> None:
    """#23: -v logs the engine's diagnostics on stderr, -q leaves only the results (and the
    error line of bad input); stdout is the same either way."""
    import subprocess
    import sys

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "shapeverify", *args],
            capture_output=True, text=True, cwd=tmp_path, timeout=600, check=False,
        )  # fmt: skip

    v = run("-vv", "prove", "--only", "2.2/path-loss-far", "-o", "a", "-j", "1")
    q = run("-q", "prove", "--only", "2.2/path-loss-far", "-o", "b", "-j", "1")
    assert v.returncode == q.returncode == 0, v.stderr + q.stderr
    assert "INFO shapeverify.engine.runner: verifying 2 claim(s)" in v.stderr
    assert "DEBUG shapeverify.engine.runner: REFUTED 2.2/path-loss-far" in v.stderr
    assert "verifying" not in q.stderr and "INFO" not in q.stderr
    assert v.stdout.replace("a/", "b/") == q.stdout
    bad = run("-q", "check", "missing.toml")
    assert bad.returncode == 2 and "error:" in bad.stderr


def test_shape_figures_are_labelled_and_ch5_is_built_from_f(tmp_path: Path) -> None:
    """#23: every panel has x/y labels and every arrow field a colour bar; the Ch. 5 figure
    shows f = s² and −∇f only (not Eq. (4.2)'s φ)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shapeverify.reports.plotting import shape_figure
    from shapeverify.scenario import load_scenario, resolve_scenario

    for name, panels in (("seed_star", 4), ("fig5_1", 2)):
        sc = load_scenario(resolve_scenario(name))
        q = "f" if name == "fig5_1" else "phi"
        fig = shape_figure(sc.build_boundary(), sc.build_workspace(), quantity=q, n_grid=61)
        plots = [a for a in fig.axes if a.get_title()]
        assert len(plots) == panels
        labels = {(a.get_xlabel(), a.get_ylabel()) for a in plots}
        assert labels == {("x (length unit)", "y (length unit)")}
        assert len(fig.axes) == 2 * panels  # one colour bar per panel
        titles = " ".join(a.get_title() for a in plots)
        assert ("φ" not in titles) if name == "fig5_1" else ("−∇×ψ" in titles)
        plt.close(fig)


def test_prove_json_on_stdout(tmp_path: Path) -> None:
    """#23: --json puts the machine-readable result on stdout and nothing else there."""
    import json

    r = CliRunner().invoke(
        app, ["prove", "--only", "5.3.3/union/grad", "--json", "-o", str(tmp_path)]
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert [c["verdict"] for c in d["claims"]] == ["PROVED"] * 3
    assert "wrote" not in r.stdout
    assert (tmp_path / "verification-only-5_3_3_union_grad.json").exists()
    assert not (tmp_path / "verification.json").exists()  # --only never replaces the full one


def test_help_texts_render_as_written() -> None:
    """#38: Rich ate ``[[check]]`` in `simulate --help`; `plan solve --help` showed raw RST;
    help goes through click's plain layout."""
    from typer.testing import CliRunner

    from shapeverify.cli import app

    r = CliRunner().invoke(app, ["simulate", "--help"])
    assert r.exit_code == 0 and "[[check]]" in r.output
    r = CliRunner().invoke(app, ["plan", "solve", "--help"])
    assert r.exit_code == 0 and "``" not in r.output and "<bool>" not in r.output
    for sub in (["prove"], ["check"], ["plan", "list"], ["examples"], ["replay"]):
        r = CliRunner().invoke(app, [*sub, "--help"])
        assert r.exit_code == 0 and "``" not in r.output, sub


def test_global_flags_are_accepted_after_the_subcommand(tmp_path) -> None:
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "shapeverify", "plan", "solve", "seed_small_k2", "-q",
         "--method", "greedy"],
        capture_output=True, text=True, cwd=tmp_path, check=False,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "seed_small_k2" in r.stdout
