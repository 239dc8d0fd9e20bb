"""A control law outside niasa in niasa's loop: a shared library exposing niasa-control-ffi's
C ABI for one law (a drive's firmware controller compiled for the host), or a law written in
Python and compiled with numba's ``cfunc``.

The law is two C functions, those of ``crates/niasa-control-ffi/include/niasa_control.h``::

    int32_t <prefix>_reset(const P *params, S *state, double reference_m, int64_t counts,
                           double integral, double friction_model);    /* 0: ready */
    double  <prefix>_update(const P *params, S *state, double reference_m, int64_t counts,
                            double vff, double aff);                   /* force [N] */

or, for an f32 law (``precision="f32"``), those of ``niasa_<law>_f32_reset_counts`` and
``niasa_<law>_f32_update_counts`` (symbols ``<prefix>_reset_counts`` and
``<prefix>_update_counts``), the form a drive runs::

    int32_t <prefix>_reset_counts(const P *params, S *state, int64_t reference_counts,
                                  int64_t counts, float integral, float friction_model);
    float   <prefix>_update_counts(const P *params, S *state, int64_t reference_counts,
                                   int64_t counts, float vff, float aff);

niasa-core calls ``reset`` once at the start of a run and ``update`` every sample with the
reference [m] (f32: [counts], rounded to the nearest, ties to even), the encoder reading
[counts], and the feedforward velocity [m/s] and acceleration [m/s²] (f32: rounded to f32) of
the base PID's timing rule (``controller.pid``): an f32 law is fed exactly as
``controller_precision="f32"`` feeds niasa-control's own f32 build. A law runs in its own
precision; ``controller_precision="f32"`` refuses an f64 law. See
``crates/niasa-core/src/control/external.rs`` for the contract. The object keeps the library
loaded and the parameter struct (copied into an 8-byte-aligned buffer) alive: the addresses
its :meth:`~ExternalController.to_dict` hands niasa-core are valid while it lives, and only in
this process (so it cannot be saved to a file). Sent to another process (a process pool, a
dask worker), a library law is loaded there again from its path; a ``from_cfunc`` law cannot
be sent.
"""

from __future__ import annotations

import ctypes
import os
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from niasa._args import integer
from niasa._params import as_is, instance_of, one_of, param
from niasa.control._base import ControlLaw
from niasa.control.pid import Pid
from niasa.errors import ParameterError

__all__ = ["PRECISIONS", "ExternalController"]

_ARGUMENTS = (
    ctypes.c_void_p,
    ctypes.c_void_p,
    ctypes.c_double,
    ctypes.c_int64,
    ctypes.c_double,
    ctypes.c_double,
)
"""What `<prefix>_reset` and `<prefix>_update` take: params, state, reference (m), counts,
then integral and model friction (N) for the reset, feedforward velocity (m/s) and
acceleration (m/s²) for the update."""
_UPDATE = ctypes.CFUNCTYPE(ctypes.c_double, *_ARGUMENTS)

PRECISIONS = ("f64", "f32")
"""The precisions an external law may have (the signatures of its functions)."""

_SUFFIXES = {"f64": ("update", "reset"), "f32": ("update_counts", "reset_counts")}
"""The symbols of a library law, after ``<prefix>_``, by precision: update, then reset."""


def _state_size(value: Any) -> int:
    """``value`` if it is an int (niasa-core checks its range: 1 to 4096 bytes)."""
    return integer("state_size", value, unit="bytes")


def _address(name: str, fn: Any) -> int:
    """The address of a compiled function: an int, or an object with ``.address`` (a numba
    ``cfunc``), or a ctypes function pointer."""
    if isinstance(fn, ctypes._CFuncPtr):  # type: ignore[attr-defined]
        address = ctypes.cast(fn, ctypes.c_void_p).value
    else:
        address = getattr(fn, "address", fn)
    if isinstance(address, bool) or not isinstance(address, int) or address <= 0:
        raise ParameterError(
            f"invalid {name} = {fn!r}: a compiled C function (a numba cfunc, a ctypes function "
            "or its address)",
            name,
        )
    return address


@dataclass(frozen=True, repr=False, eq=False)
class ExternalController(ControlLaw):
    """A law of niasa-control-ffi's C ABI from a shared library, run in niasa's loop.

    Parameters
    ----------
    library : str or None
        Path of the shared library (``.so``, ``.dylib``, ``.dll``) holding the law; ``None``
        for a law made by :meth:`from_cfunc`.
    prefix : str or None
        The law's symbol prefix: the library exports ``<prefix>_reset`` and
        ``<prefix>_update`` (e.g. ``niasa_pid_f64``), and optionally
        ``size_t <prefix>_state_size(void)``.
    params : bytes
        The law's parameter struct as bytes (e.g. filled by the library's ``_init``), passed
        as ``params`` to every call; ``b""`` passes a null pointer.
    state_size : int or None, default None
        Size of the law's state struct [bytes], 1 to 4096; ``None`` asks the library's
        ``<prefix>_state_size``.
    pid : Pid or None, default None
        The base PID: its feedforward gains and ``feedforward_timing`` choose the ``vff`` and
        ``aff`` the loop hands the law (and prime the delay line at rest); linear analysis
        reads its gains. ``None``: no feedforward gains (the reference's own velocity and
        acceleration samples are passed), zero gains.
    name : str or None, default None
        A label for reports.
    precision : {"f64", "f32"}, default "f64"
        The law's float type: ``"f64"`` calls ``<prefix>_reset`` and ``<prefix>_update``
        (e.g. ``niasa_pid_f64``), ``"f32"`` the count-reference functions
        ``<prefix>_reset_counts`` and ``<prefix>_update_counts`` (e.g. ``niasa_pid_f32``),
        fed as ``controller_precision="f32"`` feeds the built-in f32 build.
    """

    kind: ClassVar[str] = "ExternalController"

    library: str | None = param(convert=as_is)
    prefix: str | None = param(convert=as_is)
    params: bytes = param(convert=as_is)
    state_size: int | None = param(default=None, convert=as_is)
    pid: Pid | None = param(default=None, convert=instance_of(Pid))
    name: str | None = param(default=None, convert=as_is)
    precision: Literal["f64", "f32"] = param(default="f64", convert=one_of(PRECISIONS))

    def __post_init__(self) -> None:
        if self.pid is None:
            object.__setattr__(self, "pid", Pid(0.0, 0.0, 0.0))
        if not isinstance(self.params, bytes | bytearray | memoryview):
            raise ParameterError(
                f"invalid params = {self.params!r}: the parameter struct as bytes", "params"
            )
        object.__setattr__(self, "params", bytes(self.params))
        # Checked before the library is read: it names the symbols.
        one_of(PRECISIONS)("precision", self.precision, "")
        functions = self.__dict__.get("_functions")
        if functions is None:
            update, reset, size = self._load()
        else:
            update, reset = functions
            size = self.state_size
        object.__setattr__(self, "state_size", _state_size(size))
        object.__setattr__(self, "_update", update)
        object.__setattr__(self, "_reset", reset)
        n = len(self.params)
        buffer = (ctypes.c_uint64 * max(1, (n + 7) // 8))()
        ctypes.memmove(buffer, self.params, n)
        object.__setattr__(self, "_buffer", buffer)
        super().__post_init__()

    def _load(self) -> tuple[int, int, Any]:
        """Loads the library; the addresses of update and reset and the state size."""
        if not isinstance(self.library, str | os.PathLike):
            raise ParameterError(
                f"invalid library = {self.library!r}: the path of a shared library", "library"
            )
        if not (isinstance(self.prefix, str) and self.prefix.isidentifier()):
            raise ParameterError(
                f"invalid prefix = {self.prefix!r}: the C symbol prefix of the law", "prefix"
            )
        path = os.fspath(self.library)
        try:
            lib = ctypes.CDLL(path)
        except OSError as e:
            raise ParameterError(f"invalid library = {path!r}: {e}", "library") from None
        object.__setattr__(self, "_cdll", lib)  # keeps the library loaded

        def symbol(suffix: str) -> Any:
            try:
                return getattr(lib, f"{self.prefix}_{suffix}")
            except AttributeError:
                return None

        found = {s: symbol(s) for s in _SUFFIXES[self.precision]}
        missing = [f"{self.prefix}_{s}" for s, f in found.items() if f is None]
        if missing:
            raise ParameterError(
                f"invalid prefix = {self.prefix!r}: {path!r} has no symbol {' or '.join(missing)}",
                "prefix",
            )
        size = self.state_size
        if size is None:
            query = symbol("state_size")
            if query is None:
                raise ParameterError(
                    f"invalid state_size = None: {path!r} has no {self.prefix}_state_size; "
                    "give the size of the law's state struct [bytes]",
                    "state_size",
                )
            query.restype = ctypes.c_size_t
            query.argtypes = []
            size = int(query())
        update, reset = (found[s] for s in _SUFFIXES[self.precision])
        return _address("update", update), _address("reset", reset), size

    @classmethod
    def from_cfunc(
        cls,
        update: Any,
        reset: Any = None,
        params: bytes = b"",
        state_size: int = 64,
        *,
        pid: Pid | None = None,
        name: str | None = None,
        precision: Literal["f64", "f32"] = "f64",
    ) -> ExternalController:
        """A law compiled at run time, e.g. by numba's ``cfunc`` with the C ABI's signatures
        (``float64(voidptr, voidptr, float64, int64, float64, float64)`` for ``update``,
        ``int32(...)`` the same for ``reset``; with ``precision="f32"``,
        ``float32(voidptr, voidptr, int64, int64, float32, float32)`` and
        ``int32(...)`` the same: the count-reference form); each argument is the function
        object (its ``.address`` is read) or its address.

        ``reset=None`` starts the state zeroed; ``state_size`` is the state's size [bytes]
        (1 to 4096), the other parameters as in the class. The function objects are kept
        alive on the result.
        """
        obj = object.__new__(cls)
        fields = {
            "library": None,
            "prefix": None,
            "params": params,
            "state_size": state_size,
            "pid": pid,
            "name": name,
            "precision": precision,
        }
        for k, v in fields.items():
            object.__setattr__(obj, k, v)
        addresses = (_address("update", update), 0 if reset is None else _address("reset", reset))
        object.__setattr__(obj, "_functions", addresses)
        object.__setattr__(obj, "_callbacks", (update, reset))  # keeps them alive
        obj.__post_init__()
        return obj

    def replace(self, **changes: Any) -> ExternalController:
        """A copy with some parameters changed (a law from :meth:`from_cfunc` keeps its
        functions and their precision; only ``params``, ``state_size``, ``pid`` and ``name``
        change)."""
        if self.__dict__.get("_functions") is None:
            new: ExternalController = super().replace(**changes)
            return new
        fixed = sorted(set(changes) - {"params", "state_size", "pid", "name"})
        if fixed:
            raise ParameterError(
                f"invalid {fixed[0]}: a law from ExternalController.from_cfunc has no library "
                "or prefix to change (make a new one)",
                fixed[0],
            )
        kept = {"params": self.params, "state_size": self.state_size, "pid": self.pid}
        update, reset = self.__dict__["_callbacks"]
        merged = {**kept, "name": self.name, "precision": self.precision, **changes}
        return type(self).from_cfunc(update, reset, **merged)

    def to_dict(self) -> dict[str, Any]:
        """What niasa-core reads: the base PID, the functions' and the parameter struct's
        addresses (valid in this process while this object lives) and the sizes [bytes]."""
        buffer = self.__dict__["_buffer"]
        n = len(self.params)
        return {
            "kind": self.kind,
            "pid": self.pid.to_dict() if self.pid is not None else None,
            "update": self.__dict__["_update"],
            "reset": self.__dict__["_reset"],
            "params": ctypes.addressof(buffer) if n else 0,
            "params_size": n,
            "state_size": self.state_size,
            "precision": self.precision,
        }

    def __reduce__(self) -> tuple[Any, ...]:
        """A library law travels to another process (a process pool, a dask worker) as its
        fields and is loaded there again from ``library`` (which must exist at that path on
        the worker); a :meth:`from_cfunc` law is refused: its functions exist only here."""
        if self.__dict__.get("_functions") is not None:
            raise ParameterError(
                "invalid controller: a law from ExternalController.from_cfunc lives in this "
                "process (its compiled functions) and cannot be sent to another (a process "
                "pool or a dask worker); run it on threads (no executor), or compile it into "
                "a shared library and use ExternalController(library, prefix, params)",
                "controller",
            )
        fields = (
            self.library,
            self.prefix,
            self.params,
            self.state_size,
            self.pid,
            self.name,
            self.precision,
        )
        return (type(self), fields)

    def save(self, path: Any) -> Any:
        """Refused: an external law lives in this process (its library and addresses)."""
        raise ParameterError(
            "invalid path: an ExternalController cannot be saved (it holds a loaded library "
            "and addresses in this process); save its library path, prefix and params instead",
            "path",
        )
