"""Four-lane float64 vectors for the 3D kernels' stencil loops (numba intrinsics).

Why hand-written: numba leaves LLVM's SLP vectorizer off by default (it miscompiled code, numba
PR 8852), and it has no SIMD types of its own. So each of the 27 stencil nodes of a 3D P2G or
G2P costs one scalar load, add and store per channel. These intrinsics give the kernels a
:data:`vec4` value (an LLVM ``<4 x double>``, AVX2's register) and the few operations their
loops need. A node's channels are then moved two or one instruction at a time.

The arithmetic is the scalar code's, lane by lane: ``vec4_fma(a, s, c)`` is ``a * s + c``
and ``vec4_scale(a, s)`` is ``a * s``. LLVM may fuse a multiply and an add into one rounding,
as it may in the scalar kernels compiled with ``fastmath``.

Use inside ``@njit`` code only::

    acc = vec4(0.0, 0.0, 0.0, 0.0)
    acc = vec4_fma(vec4_load(flat, 4 * q), w, acc)   # acc += w * flat[4 q : 4 q + 4]
    vec4_add_to(flat, 8 * q, vec4_scale(acc, 2.0))   # flat[8 q : 8 q + 4] += 2 acc
    first = vec4_get(acc, 0)
"""

from llvmlite import ir
from numba import types
from numba.extending import intrinsic, models, register_model

_DOUBLE4 = ir.VectorType(ir.DoubleType(), 4)
_I32 = ir.IntType(32)
# the scalar kernels' fastmath flags less "nnan" and "ninf", so NaN checks downstream still see NaN
_FAST = ("nsz", "arcp", "contract", "afn", "reassoc")


class Vec4Type(types.Type):
    """numba type of four float64 lanes held in one vector register."""

    def __init__(self):
        super().__init__(name="vec4")


vec4_type = Vec4Type()


@register_model(Vec4Type)
class _Vec4Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _DOUBLE4)


def _splat(builder, s):
    v = ir.Constant(_DOUBLE4, ir.Undefined)
    for i in range(4):
        v = builder.insert_element(v, s, ir.Constant(_I32, i))
    return v


def _lane_pointer(context, builder, array_type, array, index):
    """Pointer to element ``index`` of a C-contiguous 1D float64 array, as <4 x double>*."""
    ary = context.make_array(array_type)(context, builder, array)
    return builder.bitcast(builder.gep(ary.data, [index]), _DOUBLE4.as_pointer())


def _check_flat(array):
    if not (isinstance(array, types.Array) and array.dtype == types.float64
            and array.ndim == 1 and array.layout == "C"):
        raise TypeError(f"vec4 loads and stores take a C-contiguous 1D float64 array, got {array}")


@intrinsic
def vec4(typingctx, a, b, c, d):
    """The vector (a, b, c, d) of four float64 scalars."""
    sig = vec4_type(types.float64, types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        v = ir.Constant(_DOUBLE4, ir.Undefined)
        for i, x in enumerate(args):
            v = builder.insert_element(v, x, ir.Constant(_I32, i))
        return v
    return sig, codegen


@intrinsic
def vec4_fma(typingctx, a, s, c):
    """a * s + c, lane by lane, for vectors a, c and a float64 scalar s."""
    sig = vec4_type(vec4_type, types.float64, vec4_type)

    def codegen(context, builder, signature, args):
        a, s, c = args
        return builder.fadd(builder.fmul(a, _splat(builder, s), flags=_FAST), c, flags=_FAST)
    return sig, codegen


@intrinsic
def vec4_scale(typingctx, a, s):
    """a * s, lane by lane, for a vector a and a float64 scalar s."""
    sig = vec4_type(vec4_type, types.float64)

    def codegen(context, builder, signature, args):
        a, s = args
        return builder.fmul(a, _splat(builder, s), flags=_FAST)
    return sig, codegen


@intrinsic
def vec4_get(typingctx, a, lane):
    """Lane ``lane`` (0-3) of vector a, a float64."""
    sig = types.float64(vec4_type, types.intp)

    def codegen(context, builder, signature, args):
        a, lane = args
        return builder.extract_element(a, builder.trunc(lane, _I32))
    return sig, codegen


@intrinsic
def vec4_load(typingctx, flat, index):
    """flat[index : index + 4] as a vector (``flat`` a C-contiguous 1D float64 array; the
    caller keeps index + 4 within it: nothing is bounds-checked)."""
    _check_flat(flat)
    sig = vec4_type(flat, types.intp)

    def codegen(context, builder, signature, args):
        return builder.load(_lane_pointer(context, builder, signature.args[0], *args), align=8)
    return sig, codegen


@intrinsic
def vec4_add_to(typingctx, flat, index, a):
    """flat[index : index + 4] += a (as :func:`vec4_load`, nothing is bounds-checked)."""
    _check_flat(flat)
    sig = types.void(flat, types.intp, vec4_type)

    def codegen(context, builder, signature, args):
        flat, index, a = args
        ptr = _lane_pointer(context, builder, signature.args[0], flat, index)
        builder.store(builder.fadd(builder.load(ptr, align=8), a, flags=_FAST), ptr, align=8)
        return context.get_dummy_value()
    return sig, codegen
