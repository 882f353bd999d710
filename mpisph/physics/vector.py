"""What the vectorised pair loops need that Numba does not offer: a maximum LLVM can vectorise.

LLVM's loop vectoriser turns a float maximum reduction into packed instructions only under
conditions Numba's code does not meet (Numba issues 5139 and 5067), so a loop that keeps the largest
|mu_ab| for the time step stays scalar. Non-negative IEEE 754 doubles order exactly as their bit
patterns do when read as signed 64-bit integers, and an integer maximum reduction does vectorise:
the pair loops keep the bits of the largest value and turn them back into a float at the end.

VECTOR and INNER are the compile options of every vectorised pair loop: reassociation allowed, as the
vectorised sums need it (they stay deterministic: physics/rates.py), and the division of numpy's
error model, without which a loop that divides is not vectorised. INNER is for the small sums inlined
into a traversal.

The pair loops run in the precision of the fields they are given (physics.pair_precision): float64,
or float32 with float64 sums. A Python float literal is a float64 to Numba and would promote float32
arithmetic to float64, so every constant of a pair term is written real(x, value): value in x's
precision.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

VECTOR = {"cache": True, "fastmath": True, "error_model": "numpy"}
INNER = dict(VECTOR, inline="always")


@intrinsic
def float_bits(typingctx, value):
    """The bit pattern of a float64 as an int64, of a float32 as an int32 (for value >= 0 it orders as the
    value does)."""
    width = value.bitwidth
    signature = getattr(types, f"int{width}")(value)

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(width))

    return signature, codegen


@intrinsic
def bits_float(typingctx, bits):
    """The float whose bit pattern is this int64 or int32 (the inverse of float_bits)."""
    width = bits.bitwidth
    signature = getattr(types, f"float{width}")(bits)

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType() if width == 64 else ir.FloatType())

    return signature, codegen


@intrinsic
def real(typingctx, like, value):
    """value as a float of the precision of like (a float32 or float64, or an array of them). An
    intrinsic, so that it is part of the caller's own code and a constant value folds: an overload
    compiled apart would be a call the loop vectoriser cannot see through."""
    kind = like.dtype if isinstance(like, types.Array) else like
    target = types.float32 if isinstance(kind, types.Float) and kind.bitwidth == 32 else types.float64
    signature = target(like, value)

    def codegen(context, builder, sig, args):
        return context.cast(builder, args[1], sig.args[1], target)

    return signature, codegen
