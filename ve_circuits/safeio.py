"""Reading input files and writing output files safely.

Every file ve_circuits reads (netlists, ``.include`` files, CSV series, cards,
hand models) goes through :func:`read_input`: only regular files (no FIFO,
device, socket or folder, which could block or never end), at most
:data:`MAX_INPUT_BYTES` bytes, checked *before* reading; a symlink loop or an
unreadable file is an error naming the path and the reason.

Every file written goes through :func:`write_atomic`: the data go to a
temporary file in the target's folder, which is flushed and ``fsync``-ed and
then renamed over the target, so the target is always either the old file or
the complete new one - never a truncated one, even after a full disk, a
``SIGTERM`` or a crash.  Without ``force`` an existing target is left alone
(checked again just before the rename).  :func:`final_plot_path` gives the
name matplotlib really writes (``out`` -> ``out.png``), so that is the name
checked for existence.

Examples
--------
>>> import tempfile, os
>>> with tempfile.TemporaryDirectory() as d:
...     p = os.path.join(d, "a.txt")
...     _ = write_atomic(p, b"one\\n", force=False)
...     read_input(p, what="a text file")
b'one\\n'
>>> final_plot_path("card").name, final_plot_path("card.svg").name
('card.png', 'card.svg')
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from ve_circuits.errors import InputFileError, OutputFileError

__all__ = [
    "MAX_INPUT_BYTES",
    "PLOT_FORMATS",
    "decode_text",
    "final_plot_path",
    "read_input",
    "write_atomic",
]

#: The largest input file read, in bytes (a netlist of 10^5 elements is ~3 MB).
MAX_INPUT_BYTES = 64 * 1024 * 1024

#: File name extensions matplotlib writes; any other name gets ``.png`` added.
PLOT_FORMATS = ("png", "svg", "pdf", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp")


def _kind(mode: int) -> str:
    for test, noun in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return noun
    return "not a regular file"


def read_input(path: str | Path, *, what: str, limit: int = MAX_INPUT_BYTES,
               error: type[InputFileError] | Callable[..., Exception] = InputFileError) -> bytes:
    """The bytes of the regular file ``path``, refused before reading if unsafe.

    Raises ``error(message, source=path, expected=what)`` (by default
    :class:`~ve_circuits.errors.InputFileError`) for a missing file, a folder,
    a FIFO, a device or socket, a symlink loop, a file larger than ``limit``
    bytes, or any OS error - each message names the reason.

    Examples
    --------
    >>> try:
    ...     read_input("/dev/zero", what="a netlist file")
    ... except InputFileError as err:
    ...     print(err.message)
    is a character device, not a regular file
    """
    name = str(path)

    def fail(message: str) -> Exception:
        return error(message, source=name, expected=what)

    try:
        info = os.stat(name)  # follows symlinks; a loop is ELOOP
    except FileNotFoundError:
        raise fail("no such file") from None
    except OSError as err:
        raise fail(_reason(err)) from None
    if not stat.S_ISREG(info.st_mode):
        raise fail(f"is {_kind(info.st_mode)}, not a regular file")
    if info.st_size > limit:
        raise fail(f"is {info.st_size} bytes long (the limit is {limit} bytes)")
    try:
        # O_NONBLOCK: if the path was swapped for a FIFO since the stat, open
        # does not wait for a writer; fstat below then refuses it.
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as err:
        raise fail(_reason(err)) from None
    with os.fdopen(fd, "rb") as handle:
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise fail("is not a regular file")
            data = handle.read(limit + 1)
        except OSError as err:
            raise fail(_reason(err)) from None
    if len(data) > limit:  # the file grew after the stat
        raise fail(f"is more than {limit} bytes long")
    return data


def decode_text(data: bytes) -> str:
    r"""Text of a data file: UTF-8 (a byte-order mark is dropped), or UTF-16 when it starts
    with a UTF-16 byte-order mark (spreadsheets' "Unicode text" export).

    Raises ``UnicodeDecodeError`` for bytes that are neither (UTF-16 must be mostly ASCII,
    as a data file is).

    >>> decode_text("t,x\n".encode("utf-16")), decode_text(b"\xef\xbb\xbft,x\n")
    ('t,x\n', 't,x\n')
    """
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        text = data.decode("utf-16")
        # a data file is mostly ASCII; binary bytes after 0xff 0xfe decode as CJK
        if sum(ord(c) < 128 for c in text) < 0.95 * len(text):
            raise UnicodeDecodeError("utf-16", data, 0, 2, "not text in UTF-16 either")
        return text
    return data.decode("utf-8-sig")


def _reason(err: OSError) -> str:
    if err.errno == errno.ELOOP:
        return "symlink loop (too many levels of symbolic links)"
    return err.strerror or str(err)


def final_plot_path(path: str | Path) -> Path:
    """The file a plot to ``path`` is written to: ``.png`` is added unless the
    name already ends in a format matplotlib knows (see :data:`PLOT_FORMATS`)."""
    target = Path(path)
    if target.suffix.lower().lstrip(".") in PLOT_FORMATS:
        return target
    return target.with_name(target.name + ".png")


def write_atomic(path: str | Path, data: bytes | str | Callable[[IO[bytes]], None], *,
                 force: bool) -> Path:
    """Write ``data`` to ``path`` atomically and return the path.

    ``data`` is bytes, text (written as UTF-8) or a function that writes to a
    binary file object (e.g. ``lambda f: fig.savefig(f, format="png")``).  The
    temporary file lives in the target's folder (so the rename stays on one
    file system), is fsync-ed, and is removed on any failure, including
    ``KeyboardInterrupt`` and ``SystemExit`` (the CLI turns ``SIGTERM`` into
    one).  Without ``force`` an existing ``path`` is never replaced.

    Raises :class:`~ve_circuits.errors.OutputFileError` naming the path and
    the OS reason (full disk, permission, missing folder, ...).
    """
    name = str(path)
    target = _writable_target(Path(path), name)
    if target.exists() and not force:
        raise OutputFileError(f"{name} exists; not overwriting it (use --force to replace it)",
                              source=name)
    folder = target.parent
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=folder)
    except OSError as err:
        raise OutputFileError(f"cannot write {name}: {_reason(err)}", source=name) from None
    done = False
    try:
        # mkstemp makes the file private (0600): give it the mode a plain open()
        # would (0666 less the umask), or the replaced file's mode.
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except OSError:
            mode = 0o666 & ~_umask()
        os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as handle:
            if callable(data):
                data(handle)
            else:
                handle.write(data.encode("utf-8") if isinstance(data, str) else data)
            handle.flush()
            os.fsync(handle.fileno())
        if force:
            os.replace(tmp, target)
        else:
            # link fails if the target appeared meanwhile: never replace unasked.
            try:
                os.link(tmp, target)
            except FileExistsError:
                raise OutputFileError(f"{name} exists; not overwriting it (use --force to "
                                      "replace it)", source=name) from None
            except OSError:  # file systems without hard links
                os.replace(tmp, target)
        done = True
    except OSError as err:
        raise OutputFileError(f"cannot write {name}: {_reason(err)}", source=name) from None
    finally:
        if not done or os.path.exists(tmp):
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    _fsync_folder(folder)
    return target


def _writable_target(target: Path, name: str) -> Path:
    """The file to rename onto: a symlink's target (the link stays a link); anything
    but a regular file or nothing (a device such as /dev/full, a FIFO, a folder) is
    refused - a rename would replace the device node itself."""
    try:
        info = os.stat(target)
    except FileNotFoundError:
        if target.is_symlink():  # a dangling link: write where it points
            return Path(os.path.realpath(target))
        return target
    except OSError as err:
        raise OutputFileError(f"cannot write {name}: {_reason(err)}", source=name) from None
    if not stat.S_ISREG(info.st_mode):
        hint = " (leave the option out to write to stdout)" if name.startswith("/dev/") else ""
        raise OutputFileError(f"cannot write {name}: it is {_kind(info.st_mode)}, not a "
                              f"regular file{hint}", source=name)
    return Path(os.path.realpath(target)) if target.is_symlink() else target


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync_folder(folder: Path) -> None:
    """Make the rename durable (best effort: some file systems refuse)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
