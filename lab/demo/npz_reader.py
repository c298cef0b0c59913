"""Reading NPZ archives from untrusted files: look at every header before reading any data.

Why not ``numpy.load``: it allocates whatever a member's NPY header declares (a forged
``(10**12,)`` shape asks for 7 TiB), reads every member including ones nobody asked for,
describes random bytes as pickled data, and lets a truncated archive or a bad CRC escape as
``zipfile.BadZipFile``. Here a caller first gets each member's declared dtype and shape
(:meth:`NpzArchive.header`), checks them against its own bounds, and only then reads the data
(:meth:`NpzArchive.read`), exactly the declared number of bytes. Nothing is ever unpickled.
Every problem is an :class:`NpzError` naming the member, what was found and what was expected.
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import numpy as np

#: Longest NPY header (bytes) accepted; numpy writes 128 bytes for the arrays used here.
MAX_NPY_HEADER_BYTES = 4096
ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
NPY_MAGIC = b"\x93NUMPY"
#: What reading a damaged archive can raise besides OSError.
_ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError)


class NpzError(ValueError):
    """``key: got X; expected Y`` for one member (or ``archive`` for the whole file)."""

    def __init__(self, key: str, got: str, expected: str) -> None:
        self.key = key
        self.got = got
        self.expected = expected
        super().__init__(f"{key}: got {got}; expected {expected}")

    def __reduce__(self) -> tuple:
        return type(self), (self.key, self.got, self.expected)


@dataclass(frozen=True)
class MemberHeader:
    """A member's NPY header: what reading it would allocate."""

    shape: tuple[int, ...]
    dtype: np.dtype
    fortran_order: bool

    @property
    def nbytes(self) -> int:
        return int(np.prod(self.shape, dtype=object)) * self.dtype.itemsize


def _first_bytes(path: Path, n: int = 8) -> bytes:
    with path.open("rb") as f:
        return f.read(n)


class NpzArchive:
    """An opened NPZ file; use as a context manager. ``names``: members without ``.npy``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        start = _first_bytes(self.path)
        if start.startswith(NPY_MAGIC):
            raise NpzError(
                "archive",
                "a single .npy array",
                "an NPZ archive (numpy.savez) holding t, position, quat_xyzw, header",
            )
        if not start.startswith(ZIP_MAGIC):
            raise NpzError(
                "archive", f"data starting {start!r}", "an NPZ archive (a zip file, numpy.savez)"
            )
        try:
            self._zip = zipfile.ZipFile(self.path)
        except (*_ZIP_ERRORS, ValueError) as exc:
            raise NpzError("archive", f"a damaged zip file ({exc})", "an NPZ archive") from None
        self._members = {
            i.filename[: -len(".npy")]: i
            for i in self._zip.infolist()
            if i.filename.endswith(".npy")
        }
        self.names = tuple(self._members)

    def __enter__(self) -> NpzArchive:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self._zip.close()

    def _read_header(self, name: str, f: object) -> MemberHeader:
        fmt = np.lib.format
        try:
            version = fmt.read_magic(f)
            if version == (1, 0):
                shape, fortran, dtype = fmt.read_array_header_1_0(
                    f, max_header_size=MAX_NPY_HEADER_BYTES
                )
            elif version == (2, 0):
                shape, fortran, dtype = fmt.read_array_header_2_0(
                    f, max_header_size=MAX_NPY_HEADER_BYTES
                )
            else:
                raise ValueError(f"NPY format version {version}")
        except (*_ZIP_ERRORS, ValueError, TypeError, SyntaxError, OSError) as exc:
            raise NpzError(
                name, f"an unreadable NPY header ({str(exc)[:80]})", "a numpy.save array"
            ) from None
        return MemberHeader(tuple(int(s) for s in shape), np.dtype(dtype), bool(fortran))

    def header(self, name: str) -> MemberHeader:
        """The declared shape and dtype of member ``name`` (no data read)."""
        info = self._members[name]
        try:
            with self._zip.open(info) as f:
                return self._read_header(name, f)
        except _ZIP_ERRORS as exc:
            raise NpzError(name, f"a damaged member ({exc})", "an intact NPZ archive") from None

    def read(self, name: str, max_bytes: int) -> np.ndarray:
        """Member ``name``'s array; refused before reading if it declares over ``max_bytes``."""
        info = self._members[name]
        try:
            with self._zip.open(info) as f:
                head = self._read_header(name, f)
                if head.dtype.hasobject:
                    raise NpzError(
                        name,
                        f"dtype {head.dtype} (pickled Python objects)",
                        "plain numbers or text (pickled data is never loaded)",
                    )
                if head.nbytes > max_bytes:
                    raise NpzError(
                        name,
                        f"a declared {head.nbytes} bytes (shape {head.shape}, {head.dtype})",
                        f"at most {max_bytes} bytes",
                    )
                data = f.read(head.nbytes + 1)
        except _ZIP_ERRORS as exc:
            raise NpzError(name, f"a damaged member ({exc})", "an intact NPZ archive") from None
        except OSError as exc:
            raise NpzError(name, f"a read error ({exc})", "a readable file") from None
        if head.dtype.itemsize == 0:
            raise NpzError(name, f"dtype {head.dtype} of zero size", "numbers or text")
        if len(data) != head.nbytes:
            raise NpzError(
                name, f"{len(data)} data bytes", f"{head.nbytes} (shape {head.shape}) exactly"
            )
        order = "F" if head.fortran_order else "C"
        return np.frombuffer(data, dtype=head.dtype).reshape(head.shape, order=order)
