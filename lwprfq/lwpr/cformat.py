"""The model files of the LWPR C library (Klanke, Vijayakumar & Schaal), as plain data that :class:`~lwprfq.LWPR`
assembles itself from (:meth:`~lwprfq.LWPR.load`) and writes (:meth:`~lwprfq.LWPR.save`).

``lwpr_write_binary`` writes, in the machine's byte order (little-endian on
x86-64), 4-byte ints and 8-byte doubles: the magic ``LWPR``, the format's
version (-1), ``nIn``, ``nOut``, the kernel, the model's name, the model's
``n_data``, ``mean_x`` and ``var_x``, its parameters, then per output a
block ``SUBM`` (its index, its number of fields, its number pruned) with a
``[RF]`` block per receptive field, and ``RPWL`` at the end.  Matrices are
written column by column (``nIn`` values each, without the library's row
padding), so column j of a file's matrix is our ``A[:, j]``.  The field
statistics map one to one onto the packed store of ``lwprfq.lwpr._layout``.

Deviations, stated: with ``diag_only`` our store keeps the diagonals of a
field's metric, learning rates and meta-learning traces only (the C library
keeps, and never uses, the off-diagonal learning rates); the model-level
``mean_x`` and ``var_x``, which the C library reports and never uses, come
back as the attributes ``mean_x_`` and ``var_x_`` and are not updated by
further learning; the model's name comes back as ``name_``.
"""

from __future__ import annotations

import functools
import struct
from pathlib import Path

import numpy as np

from ..utils.io import atomic_write
from . import _layout as L

VERSION = -1  #: the C library's binary format version (``LWPR_BINIO_VERSION``)
KERNELS = ("gaussian", "bisquare")  #: ``LWPR_Kernel``: 0 Gaussian, 1 bisquare

#: what a user calls: :meth:`LWPR.load <lwprfq.LWPR.load>` and :meth:`LWPR.save <lwprfq.LWPR.save>` are built on these
__all__ = ["LWPRFileError", "read", "write"]


class LWPRFileError(ValueError):
    """A file that is not a model of the LWPR C library, or a damaged one: names the file and what is wrong.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from lwprfq import LWPR
    >>> bad = pathlib.Path(tempfile.mkdtemp()) / "notes.bin"
    >>> _ = bad.write_text("not a model")
    >>> LWPR.load(bad)
    Traceback (most recent call last):
    ...
    lwprfq.lwpr.cformat.LWPRFileError: .../notes.bin: not a model of the LWPR C library: ...
    """

    def __init__(self, path, reason: str):
        self.path = Path(path)
        super().__init__(f"{self.path}: {reason}")


class _Reader:
    """Sequential reads from the bytes of a binary model file, each failure naming what was being read."""

    def __init__(self, data: bytes, path):
        self.data, self.pos, self.path = data, 0, path

    def take(self, n: int, what: str) -> bytes:
        if self.pos + n > len(self.data):
            raise LWPRFileError(self.path, f"truncated: the file ends in {what} (byte {len(self.data)})")
        chunk = self.data[self.pos:self.pos + n]
        self.pos += n
        return chunk

    def tag(self, expected: bytes, what: str) -> None:
        got = self.take(len(expected), what)
        if got != expected:
            raise LWPRFileError(self.path, f"expected {expected.decode()!r} at {what}, found {got!r}")

    def int(self, what: str) -> int:
        return struct.unpack("<i", self.take(4, what))[0]

    def doubles(self, n: int, what: str) -> np.ndarray:
        values = np.frombuffer(self.take(8 * n, what), dtype="<f8").astype(np.float64)
        if not np.all(np.isfinite(values)):
            raise LWPRFileError(self.path, f"{what} holds a value that is not a finite number")
        return values

    def matrix(self, rows: int, columns: int, what: str) -> np.ndarray:
        return self.doubles(rows * columns, what).reshape(columns, rows).T.copy()

    def count(self, what: str, low: int, high: int | None = None) -> int:
        """An int that must lie in [low, high]."""
        n = self.int(what)
        if n < low or (high is not None and n > high):
            bound = f"in [{low}, {high}]" if high is not None else f">= {low}"
            raise LWPRFileError(self.path, f"{what} is {n}, not {bound}")
        return n


#: a field's statistics in the C library's order, with their kind: (name, "m"atrix n x n, "p"rojections
#: n x nReg, "r" a value per projection, "v"ector of n, "s"calar, "i"nteger)
RF_FIELDS = (("D", "m"), ("M", "m"), ("alpha", "m"), ("beta0", "s"), ("beta", "r"), ("c", "v"),
             ("SXresYres", "p"), ("SSs2", "r"), ("SSYres", "r"), ("SSXres", "p"), ("U", "p"), ("P", "p"),
             ("H", "r"), ("r", "r"), ("h", "m"), ("b", "m"), ("sum_w", "r"), ("sum_e_cv2", "r"), ("sum_e2", "s"),
             ("SSp", "s"), ("n_data", "r"), ("trustworthy", "i"), ("lambda", "r"), ("mean_x", "v"), ("var_x", "v"),
             ("w", "s"), ("s", "r"))
#: where each statistic lives in the packed store: (array, slot)
_STORE = {"D": ("mat", L.D), "M": ("mat", L.M), "alpha": ("mat", L.ALPHA), "b": ("mat", L.LOG_ALPHA),
          "h": ("mat", L.META_H), "beta0": ("scal", L.BETA0), "sum_e2": ("scal", L.SUM_E2), "SSp": ("scal", L.SSP),
          "w": ("scal", L.W), "trustworthy": ("scal", L.TRUST), "c": ("vec", L.C), "mean_x": ("vec", L.MEAN_X),
          "var_x": ("vec", L.VAR_X), "U": ("pvec", L.U), "P": ("pvec", L.P), "SXresYres": ("pvec", L.SXY),
          "SSXres": ("pvec", L.SXX), "beta": ("proj", L.BETA), "SSs2": ("proj", L.SS2), "SSYres": ("proj", L.SSY),
          "H": ("proj", L.H), "r": ("proj", L.RR), "sum_w": ("proj", L.SUM_W), "sum_e_cv2": ("proj", L.SUM_ECV2),
          "n_data": ("proj", L.N_DATA), "lambda": ("proj", L.LAM), "s": ("proj", L.S)}
#: the model's parameters in the C library's order after the statistics, with their kind
MODEL_FIELDS = (("diag_only", "i"), ("update_D", "i"), ("meta", "i"), ("meta_rate", "s"), ("penalty", "s"),
                ("init_alpha", "m"), ("norm_in", "v"), ("norm_out", "o"), ("init_D", "m"), ("init_M", "m"),
                ("w_gen", "s"), ("w_prune", "s"), ("init_lambda", "s"), ("final_lambda", "s"), ("tau_lambda", "s"),
                ("init_S2", "s"), ("add_threshold", "s"))


def read_binary(path, data: bytes | None = None) -> tuple[dict, list]:
    """``(head, outputs)`` of a file written by the C library's ``lwpr_write_binary`` (see :func:`read`)."""
    path = Path(path)
    r = _Reader(path.read_bytes() if data is None else data, path)
    r.tag(b"LWPR", "the magic number")
    version = r.int("the format version")
    if version != VERSION:
        raise LWPRFileError(path, f"binary format version {version}; this reader knows version {VERSION}")
    head = {"nIn": r.count("nIn", 1), "nOut": r.count("nOut", 1), "kernel": r.int("the kernel")}
    n, n_out = head["nIn"], head["nOut"]
    head["name"] = r.take(r.count("the name's length", 0), "the name").decode("latin-1")
    head["n_data"] = r.count("n_data", 0)
    head["mean_x"], head["var_x"] = r.doubles(n, "mean_x"), r.doubles(n, "var_x")
    for name, kind in MODEL_FIELDS:
        head[name] = _read_value(r, kind, n, n_out, 0, name)
    outputs = []
    for o in range(n_out):
        r.tag(b"SUBM", f"output {o}'s block")
        if r.int(f"output {o}'s index") != o:
            raise LWPRFileError(path, f"output {o}'s block carries another index")
        n_rfs = r.count(f"output {o}'s number of fields", 0)
        n_pruned = r.count(f"output {o}'s number pruned", 0)
        fields = []
        for k in range(n_rfs):
            where = f"output {o}, field {k}"
            r.tag(b"[RF]", where)
            n_reg = r.count(f"{where}: nReg", 1, n)
            fields.append(_read_field(r, n, n_reg, where))
        outputs.append((n_pruned, fields))
    r.tag(b"RPWL", "the end of the file")
    if r.pos != len(r.data):
        raise LWPRFileError(path, f"{len(r.data) - r.pos} bytes follow the end mark RPWL")
    return checked(path, head, outputs)


_SPLIT = [name for name, _ in RF_FIELDS].index("trustworthy")  # the one int among a field's doubles


def _read_field(r: _Reader, n: int, n_reg: int, where: str) -> dict:
    """One field's statistics after its ``nReg``: the doubles before and after ``trustworthy`` read in one go."""
    field = {}
    for part in (RF_FIELDS[:_SPLIT], RF_FIELDS[_SPLIT + 1:]):
        shapes, sizes = _layout_of(part, n, n_reg)
        raw = r.take(8 * sum(sizes), f"{where}'s statistics")
        values = np.frombuffer(raw, dtype="<f8").astype(np.float64)
        if not np.all(np.isfinite(values)):
            bad = int(np.argmin(np.isfinite(values)))
            name = part[int(np.searchsorted(np.cumsum(sizes), bad, side="right"))][0]
            raise LWPRFileError(r.path, f"{where}: {name} holds a value that is not a finite number")
        offset = 0
        for (name, kind), shape, size in zip(part, shapes, sizes):
            chunk = values[offset:offset + size]
            offset += size
            if kind in ("m", "p"):
                field[name] = chunk.reshape(shape[::-1]).T.copy()  # written column by column
            elif kind == "s":
                field[name] = float(chunk[0])
            else:
                field[name] = chunk
        if "trustworthy" not in field:
            field["trustworthy"] = r.count(f"{where}: trustworthy", 0, 1)
    return field


@functools.lru_cache(maxsize=64)
def _layout_of(part: tuple, n: int, n_reg: int) -> tuple:
    """The shapes and sizes of a run of a field's statistics, for n inputs and n_reg projections."""
    shapes = [_shape(kind, n, 0, n_reg) for _, kind in part]
    return shapes, [int(np.prod(shape)) for shape in shapes]


def _shape(kind: str, n: int, n_out: int, n_reg: int) -> tuple:
    return {"m": (n, n), "p": (n, n_reg), "r": (n_reg,), "v": (n,), "o": (n_out,), "s": (1,)}[kind]


def _read_value(r: _Reader, kind: str, n: int, n_out: int, n_reg: int, what: str):
    if kind == "m":
        return r.matrix(n, n, what)
    if kind == "p":
        return r.matrix(n, n_reg, what)
    if kind == "r":
        return r.doubles(n_reg, what)
    if kind == "v":
        return r.doubles(n, what)
    if kind == "o":
        return r.doubles(n_out, what)
    if kind == "s":
        return float(r.doubles(1, what)[0])
    return r.count(what, 0, 1)  # "i": a flag


def checked(path, head: dict, outputs: list) -> tuple[dict, list]:
    """``(head, outputs)`` once the kernel is known: ``head`` the model's values, ``outputs`` per output
    ``(n_pruned, fields)``, each field a dict of the statistics of :data:`RF_FIELDS` (matrices indexed
    [row, column], a projection's vector a column)."""
    if head["kernel"] not in (0, 1):
        raise LWPRFileError(path, f"kernel {head['kernel']} is neither 0 (Gaussian) nor 1 (bisquare)")
    return head, outputs


def parameters(head: dict) -> dict:
    """The :class:`~lwprfq.LWPR` constructor's arguments that a file's ``head`` gives."""
    scalars = {k: float(head[k]) for k in ("meta_rate", "penalty", "w_gen", "w_prune", "init_lambda",
                                            "final_lambda", "tau_lambda", "init_S2", "add_threshold")}
    diag_only = bool(head["diag_only"])
    return dict(n_in=head["nIn"], n_out=head["nOut"],
                init_D=np.diagonal(head["init_D"]).copy() if diag_only else head["init_D"],
                init_alpha=head["init_alpha"], diag_only=diag_only, update_D=bool(head["update_D"]),
                meta=bool(head["meta"]), kernel=KERNELS[head["kernel"]], norm_in=head["norm_in"],
                norm_out=head["norm_out"], **scalars)


def fill_store(store, n_pruned: int, fields: list, diag_only: bool) -> None:
    """A file's fields of one output into an empty :class:`~lwprfq.lwpr._layout.RFStore`."""
    n = store.vec.shape[2]
    store.reserve(len(fields))
    for k, field in enumerate(fields):
        _into_store(store, k, field, n, diag_only)
    store.count[L.N_RFS], store.count[L.N_PRUNED] = len(fields), n_pruned
    store.repack()


def _into_store(store, k: int, field: dict, n: int, diag_only: bool) -> None:
    """One field's statistics into slot ``k`` of the packed store."""
    n_reg = len(field["beta"])
    store.nreg[k] = n_reg
    for name, (array, slot) in _STORE.items():
        value = field[name]
        target = getattr(store, array)[k]
        if array == "mat":
            target[slot] = np.diagonal(value)[None, :] if diag_only else value
        elif array == "pvec":
            target[slot, :n_reg] = value.T
        elif array == "proj":
            target[slot, :n_reg] = value
        else:
            target[slot] = value


def read_xml(path, text: bytes | None = None) -> tuple[dict, list]:
    """``(head, outputs)`` of a file written by the C library's ``lwpr_write_xml`` (see :func:`read`).

    The C library writes its numbers with six decimals, so a model read from
    its XML predicts what that file means, not what the model that wrote it
    did (the binary format keeps every bit).
    """
    import xml.etree.ElementTree as ET

    path = Path(path)
    try:
        root = ET.fromstring(path.read_bytes() if text is None else text)
    except ET.ParseError as err:
        raise LWPRFileError(path, f"not well-formed XML ({err})") from None
    if root.tag != "LWPR":
        raise LWPRFileError(path, f"the root element is <{root.tag}>, not <LWPR>")
    n, n_out = (_attr_int(path, root, a, "<LWPR>") for a in ("nIn", "nOut"))
    kernel = {"gaussian": 0, "bisquare": 1}.get(root.get("kernel", "Gaussian").lower())
    if kernel is None:
        raise LWPRFileError(path, f"unknown kernel {root.get('kernel')!r} (Gaussian or BiSquare)")
    head = {"nIn": n, "nOut": n_out, "kernel": kernel, "name": root.get("name", "")}
    values = _named(path, root, "<LWPR>")
    for name, kind in (("n_data", "n"), ("mean_x", "v"), ("var_x", "v")) + MODEL_FIELDS:
        head[name] = _xml_value(path, values, name, kind, n, n_out, 0, "the model")
    subs = _submodels(path, root, n_out)
    return checked(path, head, [_xml_output(path, subs[o], o, n, n_out) for o in range(n_out)])


def _submodels(path, root, n_out: int) -> dict:
    """The ``<SubModel>`` of each output: one each, none missing, none repeated."""
    subs = {}
    for sub in root.findall("SubModel"):
        o = _attr_int(path, sub, "out_dim", "<SubModel>")
        if not 0 <= o < n_out or o in subs:
            raise LWPRFileError(path, f"<SubModel out_dim='{o}'> is not one of the {n_out} outputs, or repeats one")
        subs[o] = sub
    for o in range(n_out):
        if o not in subs:
            raise LWPRFileError(path, f"no <SubModel> for output {o}")
    return subs


def _xml_output(path, sub, o: int, n: int, n_out: int) -> tuple[int, list]:
    """``(n_pruned, fields)`` of output ``o``'s ``<SubModel>``."""
    fields = []
    for k, rf in enumerate(sub.findall("ReceptiveField")):
        where = f"output {o}, field {k}"
        n_reg = _attr_int(path, rf, "nReg", f"<ReceptiveField> of {where}")
        if not 1 <= n_reg <= n:
            raise LWPRFileError(path, f"{where}: nReg is {n_reg}, not in [1, {n}]")
        named = _named(path, rf, where)
        fields.append({name: _xml_value(path, named, name, kind, n, n_out, n_reg, where) for name, kind in RF_FIELDS})
    declared = _attr_int(path, sub, "numRFS", "<SubModel>")
    if declared != len(fields):
        raise LWPRFileError(path, f"output {o} declares {declared} fields and holds {len(fields)}")
    n_pruned = _xml_value(path, _named(path, sub, f"output {o}"), "n_pruned", "n", n, n_out, 0, f"output {o}")
    return n_pruned, fields


def _attr_int(path, element, attribute: str, where: str) -> int:
    text = element.get(attribute)
    try:
        return int(text)
    except (TypeError, ValueError):
        raise LWPRFileError(path, f"{where}: attribute {attribute} is {text!r}, not an integer") from None


def _named(path, element, where: str) -> dict:
    """The child elements with a ``name`` attribute, by name."""
    return {child.get("name"): child for child in element if child.get("name") is not None}


def _xml_value(path, named: dict, name: str, kind: str, n: int, n_out: int, n_reg: int, where: str):
    element = named.get(name)
    if element is None:
        raise LWPRFileError(path, f"{where}: no element named {name!r}")
    try:
        numbers = [float(v) for v in (element.text or "").split()]
    except ValueError as err:
        raise LWPRFileError(path, f"{where}: {name} holds a value that does not parse ({err})") from None
    shape = {"m": (n, n), "p": (n, n_reg), "r": (n_reg,), "v": (n,), "o": (n_out,)}.get(kind, ())
    size = int(np.prod(shape)) if shape else 1
    if len(numbers) != size or not np.all(np.isfinite(numbers)):
        raise LWPRFileError(path, f"{where}: {name} holds {len(numbers)} number(s), {size} finite expected")
    if kind in ("i", "n"):
        value = numbers[0]
        if value != int(value) or value < 0 or (kind == "i" and value > 1):
            raise LWPRFileError(path, f"{where}: {name} is {value}, not {'0 or 1' if kind == 'i' else 'a count'}")
        return int(value)
    if kind == "s":
        return numbers[0]
    return np.array(numbers).reshape(shape)


def read(path) -> tuple[dict, list]:
    """A model file of the C library, binary or XML (told apart by its content), as ``(head, outputs)``.

    ``head`` holds the model's values under the C library's names (``nIn``,
    ``kernel``, ``init_D``, ...), ``outputs`` per output ``(n_pruned, fields)``
    (checked by ``checked``): plain data, which :meth:`LWPR.load
    <lwprfq.LWPR.load>` assembles into a model.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.cformat import read
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "model.bin"
    >>> LWPR(init_D=25.0).fit(np.linspace(-1, 1, 50)[:, None], np.linspace(-1, 1, 50) ** 2).save(path)
    >>> head, outputs = read(path)
    >>> head["nIn"], head["nOut"], len(outputs)
    (1, 1, 1)
    """
    path = Path(path)
    data = path.read_bytes()  # FileNotFoundError for a missing file, as open() gives
    if data[:4] == b"LWPR":
        return read_binary(path, data)
    if data.lstrip()[:1] == b"<":
        return read_xml(path, data)
    raise LWPRFileError(path, "not a model of the LWPR C library: neither the binary magic 'LWPR' nor XML")


# ----------------------------------------------------------------------------
# writing


def _diagonal_metric(values: np.ndarray, off: np.ndarray) -> np.ndarray:
    """An n x n matrix with ``values`` on its diagonal and ``off`` elsewhere."""
    m = off.copy()
    np.fill_diagonal(m, values)
    return m


def head_of(values: dict, par: np.ndarray, init: np.ndarray) -> dict:
    """A file's ``head`` from a model's ``values`` (``nIn``, ``nOut``, ``kernel`` by name, ``name``,
    ``n_data``, ``mean_x``, ``var_x``, ``diag_only``, ``update_D``, ``meta``, ``norm_in``, ``norm_out``) and
    its validated parameter arrays ``par`` and ``init`` (see :mod:`._layout`)."""
    head = dict(values, kernel=KERNELS.index(values["kernel"]), meta_rate=par[L.META_RATE],
                penalty=par[L.PENALTY], init_alpha=init[L.INIT_ALPHA], init_D=init[L.INIT_D], init_M=init[L.INIT_M])
    for name, slot in (("w_gen", L.W_GEN), ("w_prune", L.W_PRUNE), ("init_lambda", L.INIT_LAMBDA),
                       ("final_lambda", L.FINAL_LAMBDA), ("tau_lambda", L.TAU_LAMBDA), ("init_S2", L.INIT_S2),
                       ("add_threshold", L.ADD_THRESHOLD)):
        head[name] = float(par[slot])
    return head


def store_fields(store, init: np.ndarray, diag_only: bool) -> tuple[int, list]:
    """``(n_pruned, fields)`` of one output's store, as a file holds them (the inverse of :func:`fill_store`).

    With ``diag_only`` the off-diagonal entries the C library keeps but never
    changes come back as it sets them: 0 in D, M and h, ``init_alpha`` in
    alpha, ``log(init_alpha + 1e-10)`` above the diagonal of b (0 below).
    """
    n = store.vec.shape[2]
    zeros = np.zeros((n, n))
    log_alpha = np.triu(np.log(init[L.INIT_ALPHA] + 1e-10))
    off = {"D": zeros, "M": zeros, "h": zeros, "alpha": init[L.INIT_ALPHA], "b": log_alpha}
    fields = []
    for k in range(store.n_rfs):
        n_reg = int(store.nreg[k])
        field = {}
        for name, (array, slot) in _STORE.items():
            value = getattr(store, array)[k]
            if array == "mat":
                field[name] = _diagonal_metric(value[slot, 0], off[name]) if diag_only else value[slot].copy()
            elif array == "pvec":
                field[name] = value[slot, :n_reg].T.copy()
            elif array == "proj":
                field[name] = value[slot, :n_reg].copy()
            else:
                field[name] = value[slot].copy() if array == "vec" else float(value[slot])
        field["trustworthy"] = int(field["trustworthy"])
        fields.append(field)
    return int(store.count[L.N_PRUNED]), fields


def write_binary(head: dict, outputs: list, path) -> None:
    """Write a model's ``(head, outputs)`` as the C library's ``lwpr_write_binary`` does (its
    ``lwpr_read_binary`` reads it)."""
    n, n_out = head["nIn"], head["nOut"]
    name = head["name"].encode("latin-1")
    parts = [b"LWPR", struct.pack("<4i", VERSION, n, n_out, head["kernel"]), struct.pack("<i", len(name)), name,
             struct.pack("<i", head["n_data"]), _doubles(head["mean_x"]), _doubles(head["var_x"])]
    parts += [_binary_value(head[key], kind) for key, kind in MODEL_FIELDS]
    for o, (n_pruned, fields) in enumerate(outputs):
        parts += [b"SUBM", struct.pack("<3i", o, len(fields), n_pruned)]
        for field in fields:
            parts += [b"[RF]", struct.pack("<i", len(field["beta"]))]
            parts += [_binary_value(field[key], kind) for key, kind in RF_FIELDS]
    parts.append(b"RPWL")
    _atomic(path, b"".join(parts))


def _doubles(a) -> bytes:
    return np.ascontiguousarray(a, dtype="<f8").tobytes()


def _binary_value(value, kind: str) -> bytes:
    if kind in ("m", "p"):
        return _doubles(np.asarray(value).T)  # column by column
    if kind == "i":
        return struct.pack("<i", int(value))
    return _doubles(np.atleast_1d(value))


def write_xml(head: dict, outputs: list, path) -> None:
    """Write a model's ``(head, outputs)`` as the C library's ``lwpr_write_xml`` lays it out, but with every digit.

    The C library writes six decimals; here each number is the shortest text
    that reads back as the same double, so that a model read from this file
    is the one written, bit for bit (and the C library's reader takes it).
    """
    kernel = ("Gaussian", "BiSquare")[head["kernel"]]
    name = f"name='{head['name']}' " if head["name"] else ""
    lines = ["<?xml version='1.0' encoding='US-ASCII' ?>",
             f"<LWPR {name}nIn='{head['nIn']}' nOut='{head['nOut']}' kernel='{kernel}'>"]
    lines += _xml_element(1, "n_data", head["n_data"], "n")
    for key, kind in (("mean_x", "v"), ("var_x", "v")) + MODEL_FIELDS:
        lines += _xml_element(1, key, head[key], kind)
    for o, (n_pruned, fields) in enumerate(outputs):
        lines.append(f"\t<SubModel out_dim='{o}' numRFS='{len(fields)}'>")
        lines += _xml_element(2, "n_pruned", n_pruned, "n")
        for field in fields:
            lines.append(f"\t\t<ReceptiveField nReg='{len(field['beta'])}'>")
            for key, kind in RF_FIELDS:
                lines += _xml_element(3, key, field[key], kind)
            lines.append("\t\t</ReceptiveField>")
        lines.append("\t</SubModel>")
    lines.append("</LWPR>")
    _atomic(path, ("\n".join(lines) + "\n").encode("ascii"))


def _xml_element(level: int, name: str, value, kind: str) -> list[str]:
    tab = "\t" * level
    if kind in ("i", "n"):
        return [f"{tab}<integer name='{name}'> {int(value)} </integer>"]
    if kind == "s":
        return [f"{tab}<scalar name='{name}'> {float(value)!r} </scalar>"]
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 2:
        rows = [tab + "".join(f" {float(v)!r}" for v in row) for row in a]
        return [f"{tab}<matrix name='{name}' rows='{a.shape[0]}' columns='{a.shape[1]}'>", *rows, f"{tab}</matrix>"]
    return [f"{tab}<vector name='{name}' length='{a.size}'>", *(f"{tab} {float(v)!r}" for v in a), f"{tab}</vector>"]


def _atomic(path, data: bytes) -> None:
    atomic_write(Path(path), lambda fh: fh.write(data))


def write(head: dict, outputs: list, path, format: str | None = None) -> None:
    """Write a model's ``(head, outputs)`` in one of the C library's formats: ``"xml"``, or ``"binary"`` (the
    default unless the file's suffix is ``.xml``).

    Examples
    --------
    A binary file written again as XML; both read back to the same model:

    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.cformat import read, write
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> X = np.linspace(-1, 1, 50)[:, None]
    >>> LWPR(init_D=25.0).fit(X, np.sin(3 * X[:, 0])).save(folder / "model.bin")
    >>> write(*read(folder / "model.bin"), folder / "model.xml")
    >>> a, b = LWPR.load(folder / "model.bin"), LWPR.load(folder / "model.xml")
    >>> bool(np.array_equal(a.predict(X), b.predict(X)))
    True
    """
    fmt = format if format is not None else ("xml" if Path(path).suffix.lower() == ".xml" else "binary")
    if fmt not in ("binary", "xml"):
        raise ValueError(f"format must be 'binary' or 'xml', got {format!r}")
    (write_xml if fmt == "xml" else write_binary)(head, outputs, path)
