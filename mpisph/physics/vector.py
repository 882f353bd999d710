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
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

VECTOR = {"cache": True, "fastmath": True, "error_model": "numpy"}
INNER = dict(VECTOR, inline="always")


@intrinsic
def float_bits(typingctx, value):
    """The bit pattern of a float64 as an int64 (for value >= 0 it orders as the value does)."""
    signature = types.int64(types.float64)

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return signature, codegen


@intrinsic
def bits_float(typingctx, bits):
    """The float64 whose bit pattern is this int64 (the inverse of float_bits)."""
    signature = types.float64(types.int64)

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return signature, codegen
