"""Build and run the generated C: host gcc round trip, arm-none-eabi footprint, QEMU run.

* :func:`host_roundtrip`: gcc with the strict warning set, run the harness, compare with
  the golden outputs (optionally under ``-fsanitize=address,undefined``).
* :func:`footprint`: arm-none-eabi-gcc for Cortex-M4F (``-Os``, newlib-nano,
  ``--gc-sections``); flash (text + data) and RAM (data + bss) of the controller as the
  difference to an empty program, the worst stack depth from the linked ELF's
  disassembly (our functions *and* libm's), and the double-precision helper calls found.
* :func:`qemu_roundtrip`: the harness for QEMU's ``mps2-an386`` (Cortex-M4F) with
  semihosting output, compared like the host run.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ....errors import ShapeverifyError
from ....safety import atomic_copy, exec_mode
from ...emit import Generated
from ...golden import compare, parse_output

STRICT = [
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Wdouble-promotion",
    "-Wconversion",
    "-Werror",
]
M4F = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
ARM_GCC = "arm-none-eabi-gcc"
QEMU = "qemu-system-arm"
INSTALL_HINT = (
    "install the Debian packages gcc-arm-none-eabi, libnewlib-arm-none-eabi and "
    "qemu-system-arm (`.ci/setup-embedded` does this)"
)


@dataclass
class ToolMissing(ShapeverifyError):
    tool: str

    def __str__(self) -> str:
        return f"{self.tool} is not installed; {INSTALL_HINT}"


def have(tool: str) -> bool:
    return shutil.which(tool) is not None


def _run(cmd: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    if not have(cmd[0]):
        raise ToolMissing(cmd[0])
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if res.returncode != 0:
        tail = res.stderr[-4000:] + res.stdout[-2000:]
        raise ShapeverifyError(f"`{' '.join(cmd)}` failed (exit {res.returncode}):\n{tail}")
    return res


def _staged(g: Generated) -> Path:
    """A fresh private folder (mode 0700) holding copies of exactly the files
    :func:`~shapeverify.codegen.emit.generate` wrote, where every compile runs: the include
    paths ``-I.``/``-Itest`` then name folders we created, so a header planted in the
    output folder (a ``stdint.h``) is never compiled in, and no symbolic link there is
    followed.  Build products are copied back into the output folder atomically."""
    d = Path(tempfile.mkdtemp(prefix=f"sv-build-{g.name}-"))
    for f in g.files:
        src = Path(f)
        rel = src.relative_to(g.out_dir)
        if src.is_symlink() or not src.is_file():
            raise ShapeverifyError(
                f"{src}: is not the regular file codegen wrote (a symbolic link or something "
                "else was put in its place); generate the code again into a fresh -o folder"
            )
        dst = d / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
    return d


def _built(g: Generated, cmd: list[str], product: str) -> Path:
    """Run the compile ``cmd`` in a staged copy of the sources; the product goes back into
    the output folder (atomically, executable) and the staged folder is removed."""
    d = _staged(g)
    try:
        _run(cmd, d)
        out = atomic_copy(d / product, g.out_dir / product)
        os.chmod(out, exec_mode())
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return out


def _sources(g: Generated) -> list[str]:
    n = g.name
    return [f"{n}.c", f"test/{n}_harness.c", f"test/{n}_vectors.c"]


def host_build(g: Generated, *, sanitize: bool = False, opt: str = "-O2", cc: str = "gcc") -> Path:
    """Compile the library and harness on the host with the strict warning set."""
    exe = g.out_dir / ("harness_asan" if sanitize else "harness_host")
    flags = STRICT + [opt, "-I.", "-Itest"]
    if sanitize:
        flags += ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g"]
    return _built(g, [cc, *flags, *_sources(g), "-lm", "-o", exe.name], exe.name)


def host_roundtrip(g: Generated, *, sanitize: bool = False) -> dict[str, Any]:
    """Build, run and compare on the host."""
    exe = host_build(g, sanitize=sanitize)
    out = _run([str(exe)], g.out_dir, timeout=120).stdout
    res = compare(g.golden, parse_output(out, g.precision))
    res["sanitize"] = sanitize
    return res


def unicycle_roundtrip(g: Generated, *, sanitize: bool = False) -> dict[str, Any]:
    """Build and run the unicycle wrapper's test on the host; compare with CasADi.

    Double: |Δ| ≤ 1e-12 · max(1, |ref|).  Float: |Δ| ≤ 1e-5 · max(|ref|, s) with
    s = (|u| + 1e-3)/l the size of the output scale, since sin/cos of a float θ carry an
    absolute error of about 1e-7.  The return code must say "saturated" exactly when
    α > 1, except within 1e-5 of α = 1 (where rounding decides).
    """
    if not g.unicycle:
        raise ShapeverifyError(f"{g.name}: this scenario has no unicycle wrapper")
    exe = g.out_dir / ("unicycle_asan" if sanitize else "unicycle_host")
    flags = STRICT + ["-O2", "-I.", "-Itest"]
    if sanitize:
        flags += ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g"]
    src = [f"{g.name}.c", f"test/{g.name}_unicycle_test.c"]
    _built(g, ["gcc", *flags, *src, "-lm", "-o", exe.name], exe.name)
    lines = [ln.split() for ln in _run([str(exe)], g.out_dir).stdout.splitlines()]
    worst, bad = 0.0, []
    for k, (case, tok) in enumerate(zip(g.unicycle, lines, strict=True)):
        _, ux, uy, l, _, _ = case["in"]
        rv, rw, alpha = case["out"]
        rc, v, w = int(tok[1]), float.fromhex(tok[2]), float.fromhex(tok[3])
        if g.precision == "double":
            err = max(abs(v - rv) / max(1.0, abs(rv)), abs(w - rw) / max(1.0, abs(rw))) / 1e-12
        else:
            s = (abs(ux) + abs(uy) + 1e-3) / l
            err = max(abs(v - rv) / max(abs(rv), s), abs(w - rw) / max(abs(rw), s)) / 1e-5
        rc_ok = abs(alpha - 1.0) < 1e-5 or rc == int(alpha > 1.0)
        worst = max(worst, err)
        if err > 1.0 or not rc_ok:
            bad.append({"case": k, "in": case["in"], "ref": case["out"], "got": [rc, v, w]})
    return {
        "ok": not bad,
        "cases": len(lines),
        "worst_ratio_to_tolerance": worst,
        "failures": bad,
    }


def _arm(g: Generated, args: list[str], out: str) -> Path:
    return _built(
        g,
        [
            ARM_GCC,
            *STRICT,
            *M4F,
            "-Os",
            "-fno-math-errno",
            "-ffunction-sections",
            "-fdata-sections",
            "-I.",
            "-Itest",
            *args,
            "-o",
            out,
        ],
        out,
    )


def arm_size(elf: Path) -> dict[str, int]:
    res = _run(["arm-none-eabi-size", "-A", "-d", str(elf)], elf.parent)
    sec: dict[str, int] = {}
    for ln in res.stdout.splitlines():
        tok = ln.split()
        if len(tok) >= 2 and tok[1].isdigit():
            sec[tok[0]] = int(tok[1])
    text = sum(
        v for k, v in sec.items() if k in (".text", ".rodata", ".ARM.exidx", ".init", ".fini")
    )
    text += sum(v for k, v in sec.items() if k.startswith((".text.", ".rodata.")))
    data = sec.get(".data", 0)
    bss = sec.get(".bss", 0)
    return {"text": text, "data": data, "bss": bss, "flash": text + data, "ram": data + bss}


_FUNC = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
_CALL = re.compile(r"\b(?:bl|blx|b\.w|b)\s+[0-9a-f]+\s+<([^>+]+)>")


def stack_usage(elf: Path, root: str) -> dict[str, Any]:
    """Worst stack depth from ``root`` through its static call graph, read off the ELF.

    Each function's frame is its prologue's ``push`` (4 B a register), ``vpush`` (4 B a
    single register) and ``sub sp, #n``; calls are ``bl``/tail ``b`` to other functions.
    Indirect calls are not followed (the generated code has none)."""
    res = _run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", str(elf)], elf.parent)
    frames: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    cur = None
    for ln in res.stdout.splitlines():
        m = _FUNC.match(ln.strip())
        if m:
            cur = m.group(2)
            frames[cur], calls[cur] = 0, set()
            continue
        if cur is None or ":" not in ln:
            continue
        ins = ln.split(":", 1)[1].strip()
        if ins.startswith(("push", "stmdb\tsp!")):
            regs = ins[ins.find("{") + 1 : ins.find("}")]
            frames[cur] += 4 * _count_regs(regs)
        elif ins.startswith("vpush"):
            regs = ins[ins.find("{") + 1 : ins.find("}")]
            frames[cur] += (8 if "d" in regs else 4) * _count_regs(regs)
        else:
            m2 = re.match(r"sub(?:\.w|w|s)?\s+sp,\s*(?:sp,\s*)?#(\d+)", ins)
            if m2:
                frames[cur] += int(m2.group(1))
        c = _CALL.search(ins)
        if c and c.group(1) != cur:
            calls[cur].add(c.group(1))
    if root not in frames:
        raise ShapeverifyError(f"{root} is not in {elf.name}")
    memo: dict[str, tuple[int, list[str]]] = {}

    def worst(f: str, path: tuple[str, ...]) -> tuple[int, list[str]]:
        if f in memo:
            return memo[f]
        best: tuple[int, list[str]] = (0, [])
        for g in calls.get(f, ()):
            if g in path or g not in frames:
                continue
            w = worst(g, (*path, f))
            if w[0] > best[0]:
                best = w
        out = (frames[f] + best[0], [f, *best[1]])
        memo[f] = out
        return out

    depth, chain = worst(root, ())
    return {"bytes": depth, "chain": chain, "frames": {f: frames[f] for f in chain}}


def _count_regs(regs: str) -> int:
    n = 0
    for part in regs.split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(re.sub(r"\D", "", b)) - int(re.sub(r"\D", "", a)) + 1
        elif part:
            n += 1
    return n


def double_calls(elf: Path) -> list[str]:
    """Double-precision helpers (``__aeabi_d*``, ``__aeabi_f2d``…) referenced in the ELF."""
    res = _run(["arm-none-eabi-objdump", "-d", str(elf)], elf.parent)
    found = set(re.findall(r"<(__aeabi_(?:d[a-z0-9]+|f2d|l2d|i2d|ui2d|ul2d))>", res.stdout))
    return sorted(found)


def footprint(g: Generated) -> dict[str, Any]:
    """Flash, RAM and worst stack of the controller alone on Cortex-M4F (see module doc)."""
    if g.precision != "float":
        raise ShapeverifyError("the Cortex-M4F footprint is measured for --precision float")
    common = ["--specs=nano.specs", "--specs=nosys.specs", "-Wl,--gc-sections"]
    empty = _arm(g, ["-DSV_EMPTY", "test/footprint_main.c", *common], "fp_empty.elf")
    full = _arm(g, [f"{g.name}.c", "test/footprint_main.c", *common, "-lm"], "fp_ctrl.elf")
    se, sf = arm_size(empty), arm_size(full)
    st = stack_usage(full, f"{g.name}_control")
    return {
        "flash": sf["flash"] - se["flash"],
        "text": sf["text"] - se["text"],
        "ram": sf["ram"] - se["ram"],
        "stack": st["bytes"],
        "stack_chain": st["chain"],
        "double_calls": double_calls(full),
        "empty_program": se,
        "with_controller": sf,
    }


def qemu_build(g: Generated) -> Path:
    return _arm(
        g,
        [
            "-DSV_SEMIHOSTING",
            "-nostartfiles",
            "-Ttarget/mps2_an386.ld",
            "--specs=nano.specs",
            "-Wl,--gc-sections",
            "target/startup_mps2.c",
            *_sources(g),
            "-lm",
        ],
        "harness_mps2.elf",
    )


def qemu_roundtrip(g: Generated, timeout: float = 120) -> dict[str, Any]:
    """Run the harness on QEMU's mps2-an386 and compare with the golden outputs."""
    if g.precision != "float":
        raise ShapeverifyError("the emulated Cortex-M4F run uses --precision float")
    elf = qemu_build(g)
    cmd = [
        QEMU,
        "-M",
        "mps2-an386",
        "-nographic",
        "-monitor",
        "none",
        "-serial",
        "none",
        "-semihosting-config",
        "enable=on,target=native",
        "-kernel",
        str(elf),
    ]
    ran = _run(cmd, g.out_dir, timeout=timeout)
    out = ran.stdout + ran.stderr  # semihosting writes to QEMU's stderr
    res = compare(g.golden, parse_output(out, g.precision))
    res["machine"] = "mps2-an386"
    return res
