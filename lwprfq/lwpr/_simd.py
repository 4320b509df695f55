"""Four-lane float64 vectors for numba kernels.

numba has no vector type, and it compiles with LLVM's SLP vectoriser off
(numba issue #8705), so scalar code written lane by lane stays scalar.  The
intrinsics here emit LLVM's ``<4 x double>`` operations directly: a vector
is a value of type :data:`f64x4`, loaded from and stored to four adjacent
float64 of an array, and a lane mask a value of type :data:`b1x4`.  Vector
arithmetic is IEEE arithmetic lane by lane (no fused multiply-add, no
reordering), so a kernel written with them computes in each lane what the
scalar code computes, bit for bit.

Only what :mod:`._lanes` needs is here.  Indices are not checked: callers
pass rows inside the buffer.  Under ``NUMBA_DISABLE_JIT=1`` the same names
are plain Python on small numpy arrays, so the kernels that use them still
run (slowly) as Python.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils, config
from numba.extending import intrinsic, models, register_model

WIDTH = 4
_DOUBLE = ir.DoubleType()
_VEC = ir.VectorType(_DOUBLE, WIDTH)
_MASK = ir.VectorType(ir.IntType(1), WIDTH)


class F64x4(types.Type):
    """Four float64, one per lane."""

    def __init__(self):
        super().__init__(name="f64x4")


class B1x4(types.Type):
    """Four booleans, one per lane."""

    def __init__(self):
        super().__init__(name="b1x4")


f64x4 = F64x4()
b1x4 = B1x4()


@register_model(F64x4)
class _F64x4Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _VEC)


@register_model(B1x4)
class _B1x4Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _MASK)


def _is_f64_array(a) -> bool:
    return isinstance(a, types.Array) and a.dtype == types.float64 and a.ndim == 1


def _vector_pointer(context, builder, array_type, array, row):
    """Address of elements WIDTH * row ... WIDTH * row + WIDTH - 1 of a 1-D float64 array."""
    data = context.make_array(array_type)(context, builder, array).data
    offset = builder.mul(row, ir.Constant(row.type, WIDTH))
    return builder.bitcast(builder.gep(data, [offset]), _VEC.as_pointer())


@intrinsic
def load(typingctx, buf, row):
    """Lanes 0..3 of ``row``: ``buf[4 * row : 4 * row + 4]``."""
    if not _is_f64_array(buf):
        return None

    def codegen(context, builder, sig, args):
        return builder.load(_vector_pointer(context, builder, sig.args[0], args[0], args[1]), align=8)

    return f64x4(buf, types.intp), codegen


@intrinsic
def store(typingctx, buf, row, v):
    """``buf[4 * row : 4 * row + 4] = v``."""
    if not _is_f64_array(buf) or v != f64x4:
        return None

    def codegen(context, builder, sig, args):
        builder.store(args[2], _vector_pointer(context, builder, sig.args[0], args[0], args[1]), align=8)
        return context.get_dummy_value()

    return types.void(buf, types.intp, f64x4), codegen


def _build(builder, vector_type, values):
    """The LLVM vector of the given lane values."""
    v = ir.Constant(vector_type, ir.Undefined)
    for i, x in enumerate(values):
        v = builder.insert_element(v, x, ir.Constant(ir.IntType(32), i))
    return v


@intrinsic
def pack(typingctx, a, b, c, d):
    """The vector (a, b, c, d)."""
    def codegen(context, builder, sig, args):
        return _build(builder, _VEC, args)

    return f64x4(types.float64, types.float64, types.float64, types.float64), codegen


@intrinsic
def splat(typingctx, x):
    """The vector (x, x, x, x)."""
    def codegen(context, builder, sig, args):
        return _build(builder, _VEC, [args[0]] * WIDTH)

    return f64x4(types.float64), codegen


@intrinsic
def lane(typingctx, v, i):
    """Element i of a vector (float64) or of a mask (bool)."""
    if v == f64x4:
        result = types.float64
    elif v == b1x4:
        result = types.boolean
    else:
        return None

    def codegen(context, builder, sig, args):
        return builder.extract_element(args[0], args[1])

    return result(v, types.intp), codegen


@intrinsic
def mask(typingctx, a, b, c, d):
    """The mask (a, b, c, d) of four booleans."""
    def codegen(context, builder, sig, args):
        return _build(builder, _MASK, args)

    return b1x4(types.boolean, types.boolean, types.boolean, types.boolean), codegen


def _binary(name, op):
    @intrinsic
    def f(typingctx, a, b):
        if a != f64x4 or b != f64x4:
            return None

        def codegen(context, builder, sig, args):
            return getattr(builder, op)(args[0], args[1])

        return f64x4(f64x4, f64x4), codegen

    f.__name__ = f.__qualname__ = name
    f.__doc__ = f"Lane-wise {op[1:]}."
    return f


add = _binary("add", "fadd")
sub = _binary("sub", "fsub")
mul = _binary("mul", "fmul")
div = _binary("div", "fdiv")


@intrinsic
def sqrt(typingctx, a):
    """Lane-wise square root (correctly rounded, as math.sqrt)."""
    if a != f64x4:
        return None

    def codegen(context, builder, sig, args):
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_VEC, [_VEC]), "llvm.sqrt.v4f64")
        return builder.call(fn, [args[0]])

    return f64x4(f64x4), codegen


@intrinsic
def gt(typingctx, a, b):
    """Lane-wise a > b (false where either is NaN)."""
    if a != f64x4 or b != f64x4:
        return None

    def codegen(context, builder, sig, args):
        return builder.fcmp_ordered(">", args[0], args[1])

    return b1x4(f64x4, f64x4), codegen


@intrinsic
def select(typingctx, m, a, b):
    """A in the lanes where m holds, b elsewhere."""
    if m != b1x4 or a != f64x4 or b != f64x4:
        return None

    def codegen(context, builder, sig, args):
        return builder.select(args[0], args[1], args[2])

    return f64x4(b1x4, f64x4, f64x4), codegen


def _mask_binary(name, op, doc):
    @intrinsic
    def f(typingctx, m1, m2):
        if m1 != b1x4 or m2 != b1x4:
            return None

        def codegen(context, builder, sig, args):
            return getattr(builder, op)(args[0], args[1])

        return b1x4(b1x4, b1x4), codegen

    f.__name__ = f.__qualname__ = name
    f.__doc__ = doc
    return f


both = _mask_binary("both", "and_", "Lane-wise m1 and m2.")
either = _mask_binary("either", "or_", "Lane-wise m1 or m2.")


@intrinsic
def all_of(typingctx, m):
    """Whether m holds in every lane."""
    if m != b1x4:
        return None

    def codegen(context, builder, sig, args):
        bits = builder.bitcast(args[0], ir.IntType(WIDTH))
        return builder.icmp_unsigned("==", bits, ir.Constant(ir.IntType(WIDTH), 2**WIDTH - 1))

    return types.boolean(b1x4), codegen


__all__ = ["WIDTH", "f64x4", "b1x4", "load", "store", "pack", "splat", "lane", "mask", "add", "sub", "mul", "div",
           "sqrt", "gt", "select", "both", "either", "all_of"]


if config.DISABLE_JIT:  # pragma: no cover - exercised in a subprocess by the tests
    # Plain Python for debugging (NUMBA_DISABLE_JIT=1): a vector is a float64
    # array of WIDTH and a mask a bool array, with the same IEEE arithmetic.
    def load(buf, row):
        return buf[WIDTH * row:WIDTH * row + WIDTH].copy()

    def store(buf, row, v):
        buf[WIDTH * row:WIDTH * row + WIDTH] = v

    def pack(a, b, c, d):
        return np.array([a, b, c, d], dtype=np.float64)

    def splat(x):
        return np.full(WIDTH, x, dtype=np.float64)

    def lane(v, i):
        return v[i]

    def mask(a, b, c, d):
        return np.array([a, b, c, d], dtype=np.bool_)

    add, sub, mul = np.add, np.subtract, np.multiply
    both, either = np.logical_and, np.logical_or
    select = np.where

    def div(a, b):
        with np.errstate(divide="ignore", invalid="ignore"):  # lanes whose branch is not taken
            return a / b

    def sqrt(a):
        with np.errstate(invalid="ignore"):
            return np.sqrt(a)

    def gt(a, b):
        return a > b

    def all_of(m):
        return bool(m.all())
