"""Treat every input as hostile: names, output paths, emitted text and atomic writes.

Everything a user's file names — a scenario's ``meta.name``, a mission, a planner
instance, a claim id — may end up in a file name, in generated C or CMake, or in HTML.
This module is the one place that says what is allowed and how it is written:

* :func:`check_name` — a documented identifier pattern (:data:`NAME_PATTERN`), refused
  otherwise with an error that says how to fix it;
* :func:`out_path` — a file inside the folder the user named, never outside it (no
  separators, no ``..``, no absolute paths, symlinks resolved);
* :func:`c_comment`, :func:`c_string`, :func:`cmake_comment` — escaping of text where it
  is emitted, so generated files never embed raw user text even if a name got past
  validation;
* :func:`atomic_write_text` / :func:`atomic_write_bytes` — a unique temporary file in the
  target's folder, flushed, then renamed over the target: a reader sees the old file or
  the new one, never a half-written one; :class:`ReportSet` replaces several files as a
  whole (all renamed after all were written).
"""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

from .errors import ShapeverifyError

#: Names from files: a letter or digit, then letters, digits, ``_`` or ``-``; at most 64.
NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}"
_NAME_RE = re.compile(rf"^{NAME_PATTERN}\Z")


class UnsafeInputError(ShapeverifyError, ValueError):
    """A name or path from user input was refused (it could escape a folder or inject code)."""


def is_safe_name(name: object) -> bool:
    """Whether ``name`` matches :data:`NAME_PATTERN`."""
    return isinstance(name, str) and bool(_NAME_RE.match(name))


def check_name(name: object, what: str = "name") -> str:
    """Return ``name`` if it matches :data:`NAME_PATTERN`, else raise a clear error.

    Parameters
    ----------
    name:
        The candidate (from a scenario, mission, instance or claim file).
    what:
        What it names, for the message (``"meta.name"``).
    """
    if is_safe_name(name):
        return name  # type: ignore[return-value]
    shown = repr(name)
    if len(shown) > 80:
        shown = shown[:77] + "..."
    raise UnsafeInputError(
        f"{what} = {shown} is not allowed: use 1-64 characters, letters, digits, '_' or '-', "
        "starting with a letter or digit (it becomes a file name and a C identifier)"
    )


def out_path(out_dir: str | Path, filename: str) -> Path:
    """``out_dir / filename``, refused unless it lies directly inside ``out_dir``.

    ``filename`` must be a single path component (no separator, not ``.``/``..``); the
    result's resolved parent must be the resolved ``out_dir`` (so a symlink planted in
    ``out_dir`` cannot redirect the write either).
    """
    if (
        not filename
        or filename in (".", "..")
        or "/" in filename
        or "\\" in filename
        or "\x00" in filename
    ):
        raise UnsafeInputError(
            f"refusing to write {filename!r}: an output file name must be one plain name "
            f"inside the folder {str(out_dir)!r}"
        )
    base = Path(out_dir)
    target = base / filename
    parent = target.parent.resolve()
    if parent != base.resolve():
        raise UnsafeInputError(f"refusing to write {target}: it is not inside {base}")
    if target.is_symlink():
        resolved = target.resolve()
        if resolved.parent != base.resolve():
            raise UnsafeInputError(
                f"refusing to write {target}: it is a symbolic link to {resolved}, outside {base}"
            )
    return target


def ensure_out_dir(out_dir: str | Path, what: str = "-o/--out") -> Path:
    """Create the output folder if needed; a clear error if it names an existing file."""
    p = Path(out_dir)
    if p.exists() and not p.is_dir():
        raise UnsafeInputError(
            f"{what} {str(p)!r} is an existing file; name a folder (it is created if missing)"
        )
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UnsafeInputError(f"cannot create the output folder {str(p)!r}: {exc}") from None
    register_out_dir(p)
    return p


# ------------------------------------------------------------------------- escaping


def _printable_ascii(text: str) -> str:
    return "".join(ch if 32 <= ord(ch) < 127 else "?" for ch in text)


def c_comment(text: object) -> str:
    """Text safe inside a C ``/* … */`` comment on one line: non-printable and non-ASCII
    characters become ``?`` and the comment delimiters ``/*``, ``*/`` are broken up."""
    s = _printable_ascii(str(text))
    s = s.replace("*/", "* /").replace("/*", "/ *")
    # a trailing backslash would splice the next line into the comment
    return s.replace("\\", "?")


def c_string(text: object) -> str:
    """The contents of a C string literal (printable ASCII, quotes and backslashes
    escaped; ``??`` trigraph starts broken up)."""
    s = _printable_ascii(str(text)).replace("\\", "\\\\").replace('"', '\\"')
    return s.replace("??", "?\\?")


def cmake_comment(text: object) -> str:
    """Text safe in a CMake ``#`` comment (one line; ``[[``/``]]`` bracket openers and
    the line break that would end the comment are removed)."""
    s = _printable_ascii(str(text))
    return s.replace("[", "(").replace("]", ")")


def terminal_text(text: object) -> str:
    """Text from a file as a terminal shows it literally: control characters (ESC, CR,
    NUL, …) become ``?``, so a file cannot redraw or hide a line it is printed on."""
    return "".join(ch if ch.isprintable() or ch == " " else "?" for ch in str(text))


def markdown_text(text: object) -> str:
    """Text safe in one Markdown table cell or line (no raw HTML, no pipes, one line)."""
    s = " ".join(str(text).split())
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace("|", "\\|")


# ------------------------------------------------------------------------- atomic writes

#: The output folders named by the user in this process (absolute, as written): below
#: them no path component may be a symbolic link (:func:`check_no_links`).
_ROOTS: list[Path] = []


def _umask() -> int:
    old = os.umask(0o022)
    os.umask(old)
    return old


def file_mode() -> int:
    """The mode a new file gets: ``0o666`` less the process's umask (as ``open`` does)."""
    return 0o666 & ~_umask()


def exec_mode() -> int:
    """The mode of a new executable: ``0o777`` less the umask."""
    return 0o777 & ~_umask()


def register_out_dir(path: str | Path) -> None:
    """Remember ``path`` as an output folder: writes below it refuse symbolic links."""
    p = Path(os.path.abspath(path))
    if p not in _ROOTS:
        _ROOTS.append(p)


def check_no_links(path: str | Path) -> Path:
    """Refuse ``path`` when it is a symbolic link, or when a folder between an output
    folder (:func:`register_out_dir`) and it is one: a link planted in the output tree
    must not redirect a write.  Returns the absolute path."""
    p = Path(os.path.abspath(path))
    if p.is_symlink():
        raise UnsafeInputError(
            f"refusing to write {p}: it is a symbolic link (remove it, or choose another -o)"
        )
    for root in _ROOTS:
        try:
            rel = p.relative_to(root)
        except ValueError:
            continue
        cur = root
        for part in rel.parts[:-1]:
            cur = cur / part
            if cur.is_symlink():
                raise UnsafeInputError(
                    f"refusing to write {p}: the folder {cur} is a symbolic link inside the "
                    f"output folder {root} (remove it, or choose another -o)"
                )
    return p


def safe_mkdir(path: str | Path) -> Path:
    """``mkdir -p`` that refuses a symbolic link anywhere below an output folder."""
    p = Path(path)
    check_no_links(p / "_")
    if p.is_symlink():
        raise UnsafeInputError(f"refusing to use {p}: it is a symbolic link")
    p.mkdir(parents=True, exist_ok=True)
    return p


def atomic_write_bytes(path: str | Path, data: bytes, mode: int | None = None) -> Path:
    """Write ``data`` to ``path`` atomically: a unique temporary file in the same folder,
    flushed to disk, then renamed over ``path``.  A symbolic link at ``path`` or in the
    output tree above it is refused; the file's mode follows the umask unless given."""
    return atomic_save(path, lambda tmp: tmp.write_bytes(data), mode=mode)


def atomic_save(path: str | Path, write: Callable[[Path], object], mode: int | None = None) -> Path:
    """Call ``write(tmp)`` on a temporary path beside ``path`` (same suffix, so writers that
    read the format off the name work), then rename it over ``path``.  Interrupted or
    failed, nothing is left under the final name and the temporary file is removed."""
    p = check_no_links(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=f".tmp{p.suffix}", dir=p.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        with open(tmp, "rb+") as fh:
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, file_mode() if mode is None else mode)
        check_no_links(p)
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return Path(path)


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """:func:`atomic_write_bytes` of ``text`` encoded."""
    return atomic_write_bytes(path, text.encode(encoding))


def atomic_copy(src: str | Path, dst: str | Path) -> Path:
    """Copy the regular file ``src`` to ``dst`` atomically (no link followed at ``dst``)."""
    return atomic_write_bytes(dst, Path(src).read_bytes())


class ReportSet:
    """Several files replaced as a whole: :meth:`add` stages each into a temporary file;
    :meth:`commit` renames them all (only after every one was written).  An exception
    before :meth:`commit` leaves the old set untouched and removes the staged files.

    Use as a context manager: the set is committed when the block ends normally.
    """

    def __init__(self, out_dir: str | Path) -> None:
        self.out_dir = Path(out_dir)
        self._staged: list[tuple[str, Path]] = []

    def add(self, filename: str, data: str | bytes) -> Path:
        target = out_path(self.out_dir, filename)
        check_no_links(target)
        raw = data.encode("utf-8") if isinstance(data, str) else data
        fd, tmp = tempfile.mkstemp(prefix=f".{filename}.", suffix=".tmp", dir=self.out_dir)
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, file_mode())
        self._staged.append((tmp, target))
        return target

    def commit(self) -> list[Path]:
        done = []
        for _, target in self._staged:
            check_no_links(target)
        for tmp, target in self._staged:
            os.replace(tmp, target)
            done.append(target)
        self._staged = []
        return done

    def discard(self) -> None:
        for tmp, _ in self._staged:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
        self._staged = []

    def __enter__(self) -> ReportSet:
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.discard()


def private_dir(path: str | Path) -> Path:
    """A cache folder private to this user: created with mode 0700; refused when it is
    writable by others or owned by someone else (a planted library could run)."""
    p = Path(path)
    p.mkdir(mode=0o700, parents=True, exist_ok=True)
    st = p.stat()
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        raise UnsafeInputError(
            f"the cache folder {p} belongs to another user; set SHAPEVERIFY_CACHE to a "
            "folder of your own"
        )
    if st.st_mode & 0o022:
        raise UnsafeInputError(
            f"the cache folder {p} is writable by others (mode {st.st_mode & 0o777:o}); "
            f"run 'chmod 700 {p}' or set SHAPEVERIFY_CACHE to a private folder"
        )
    return p


def names_unique(names: Iterable[str], what: str) -> None:
    """Refuse repeated names (two outputs would overwrite each other)."""
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise UnsafeInputError(f"{what} {n!r} appears twice; names must be unique")
        seen.add(n)
