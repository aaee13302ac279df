"""The allocation's active-set step as straight-line single-precision C: the firmware's
``alloc_step`` in src/aerobat_guard.c (docs/codegen.md, "Cost").

It is :meth:`~aerobat.design.law.allocation.BoundedAllocation.step` written out for one
layout, with the scaled rows A, the limits and the release test's constants as float
literals and the free set as the bits of an unsigned (bit i: thruster i free), so that
what a thruster does not need is not computed:

- r = w_s - A_B f_B: the columns of the fixed thrusters only, their nonzero entries only;
- z = K r (K the set's row of the table ``ALLOC_K``): the free thrusters' rows first; the
  fixed thrusters' rows (their multipliers) only when no free thruster is beyond a limit,
  the one case that reads them;
- block (a free optimum beyond a limit): the ratio test over the thrusters beyond their
  limit only, by cross-multiplication (one division: alpha), the move over the free
  thrusters only, the blocking ones fixed;
- release (otherwise): f = z on the free thrusters, the fixed one whose multiplier has the
  largest wrong sign released, or done.

The operations are the law's, in the law's order where they are the same (the ratio test's
comparisons, the release test's (side - slope f) (z - f) - tol), so the double reference
and the firmware take the same decisions but where float rounding decides a tie (the SIL
tests bound what that may cost). Written as C from Python rather than generated from the
SX of ``step``: CasADi's code has no branches, so it computes every thruster's every case
and selects with products of flags (about 440 instructions per step on the Cortex-M4F,
against about 200 here, benchmarks/README.md).
"""

from __future__ import annotations

import numpy as np

from aerobat.codegen.casadi_c import count_divisions, float_literal
from aerobat.design.law.allocation import BoundedAllocation

#: the C function's name and signature (the template's loop calls it)
SIGNATURE = "static int alloc_step(float f[AEROBAT_NU], unsigned *set, const float ws[NR])"


def step_c(alloc: BoundedAllocation) -> str:
    """``alloc_step`` for ``alloc`` (module docstring): f (the thrusts, within the limits)
    and ``*set`` (the free set's bits, the row of ALLOC_K) updated in place; returns 1 when
    the step is done (f is the optimum: nothing is changed but f = z on the free
    thrusters, as the law's done step), else 0."""
    A = alloc.A
    lo, hi = np.asarray(alloc.lo, float), np.asarray(alloc.hi, float)
    nr, n = A.shape
    side, slope, tol = alloc.release_test()
    LO = [float_literal(v) for v in lo]
    HI = [float_literal(v) for v in hi]

    def bit(i: int) -> str:
        return f"{1 << i}u"

    def z_row(i: int) -> str:
        return " + ".join(f"K[{i * nr + j}] * r{j}" for j in range(nr))

    def beyond(i: int) -> str:
        return f"(z{i} < {LO[i]} || z{i} > {HI[i]})"

    L = [
        "/* one active-set step of the allocation (codegen/allocation_c.py): f and the free set",
        " * (bit i: thruster i free) in place; 1 when done (f the optimum) */",
        SIGNATURE + " {",
        "    const unsigned fr = *set;",
        "    const float *K = ALLOC_K[fr];",
        "    float " + ", ".join(f"r{j} = ws[{j}]" for j in range(nr)) + ";",
        "    float " + ", ".join(f"z{i} = 0.0F" for i in range(n)) + ";",
        "    unsigned next = fr, out = 0u; /* out: the free thrusters whose z is beyond a limit */",
        "    /* r = w_s - A_B f_B: the fixed thrusters' columns */",
    ]
    for i in range(n):
        col = [(float(A[j, i]), j) for j in range(nr) if np.float32(A[j, i]) != 0]
        terms = " ".join(f"r{j} {'+' if c < 0 else '-'}= {float_literal(abs(c))} * f[{i}];" for c, j in col)
        L.append(f"    if (!(fr & {bit(i)})) {{ {terms} }}")
    L.append("    /* the free thrusters' optimum z = K r, and whether one is beyond a limit */")
    for i in range(n):
        L.append(f"    if (fr & {bit(i)}) {{ z{i} = {z_row(i)}; if {beyond(i)} out |= {bit(i)}; }}")
    L += [
        "    if (out) {",
        "        /* block: towards z until the first thruster reaches its limit (the smallest",
        "         * |c - f| / |z - f| over those beyond, compared by cross-multiplication) */",
        "        float num = 1.0F, den = 1.0F, alpha;",
        "        float " + ", ".join(f"n{i} = 0.0F, d{i} = 0.0F" for i in range(n)) + ";",
    ]
    for i in range(n):
        L += [
            f"        if (out & {bit(i)}) {{",
            f"            n{i} = fabsf((z{i} < {LO[i]} ? {LO[i]} : {HI[i]}) - f[{i}]);",
            f"            d{i} = fabsf(z{i} - f[{i}]);",
            f"            if (n{i} * den < num * d{i}) {{ num = n{i}; den = d{i}; }}",
            "        }",
        ]
    L.append("        alpha = num / den;")
    for i in range(n):
        L += [
            f"        if (fr & {bit(i)}) {{",
            f"            float p = z{i} - f[{i}], v = f[{i}] + alpha * p;",
            "            /* a blocking thruster: past its limit, then clipped to it */",
            f"            if ((out & {bit(i)}) && n{i} * den <= num * d{i}) {{ v += p; next &= ~{bit(i)}; }}",
            f"            f[{i}] = v < {LO[i]} ? {LO[i]} : (v > {HI[i]} ? {HI[i]} : v);",
            "        }",
        ]
    L += [
        "        *set = next;",
        "        return 0;",
        "    } else {",
        "        /* release: f = z; the fixed thruster whose z is the farthest inside its range",
        "         * (its multiplier of the wrong sign), past the tolerance, comes free */",
        "        float best = 0.0F;",
        "        float " + ", ".join(f"w{i} = 0.0F" for i in range(n)) + ";",
    ]
    for i in range(n):
        wrong = (
            f"({float_literal(side[i])} - {float_literal(slope[i])} * f[{i}]) * (z{i} - f[{i}])"
            f" - {float_literal(tol[i])}"
        )
        L += [
            f"        if (fr & {bit(i)}) {{",
            f"            f[{i}] = z{i};",
            "        } else {",
            f"            z{i} = {z_row(i)};",
            f"            w{i} = {wrong};",
            f"            if (w{i} > best) best = w{i};",
            "        }",
        ]
    L.append("        if (!(best > 0.0F)) return 1;")
    for i in range(n):
        L.append(f"        if (!(fr & {bit(i)}) && w{i} >= best) next |= {bit(i)};")
    L += ["        *set = next;", "        return 0;", "    }", "}"]
    return "\n".join(L) + "\n"


def operations(code: str) -> dict[str, int]:
    """Divisions and square roots of one step (the larger branch: both are counted, only
    block divides), counted in the C text as in the generated functions'."""
    return {"divisions": count_divisions(code), "square_roots": code.count("sqrtf(")}
