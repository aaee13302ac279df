"""Single-precision C from CasADi Functions (docs/design.md, "Code generation").

CasADi 3.8's ``CodeGenerator`` with ``casadi_real = float`` still writes the double math
functions (``sin``, ``sqrt``, ``fmin``, ...) and double literals (``3.4999999999999998e-01``),
so every such operation would promote to double (``-Wdouble-promotion`` catches them, and
on an FPU-less or single-precision core each one is a software double routine of 37 to
500 cycles). The post-pass here, applied to the generated text:

1. maps the C99 double math functions to their float versions (``sin`` -> ``sinf``, ...);
2. writes every floating literal as a float literal (``0.35F``), with the shortest
   decimal that rounds to the same float;
3. replaces each division by a literal constant, written in the division or held in a
   work variable that was assigned the literal (:func:`constant_divisors`), by a
   multiplication with its reciprocal (the ESP32 has no hardware float divide: about 170
   cycles against 1 for a multiply), and repeated divisions by the same variable by one
   reciprocal and multiplications (:func:`shared_reciprocals`);
4. inlines CasADi's fmin/fmax helpers (C99 semantics, no library call);
5. drops CasADi's null checks on each argument read and result write
   (``arg[1]? arg[1][4] : 0``, ``if (res[0]!=0)``; :func:`direct_io`): the component's API
   (codegen/templates/) passes every argument and result of the generated functions,
   which are private to the component (``src/aerobat_gen.h``);
6. drops CasADi's standard API functions the component does not call (checkout,
   sparsity, names, ...; :func:`strip_api`), keeping the entry points and their
   ``*_work``, which the code generator reads;
7. puts the banner on top.

:func:`count_divisions` counts the divisions left (by a variable) per call.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

MATH = (
    "acos asin atan2 atan ceil cosh cos erf exp fabs floor fmax fmin fmod log10 log pow sinh sin sqrt tanh tan"
).split()
_MATH_RE = re.compile(r"(?<![\w.])(" + "|".join(MATH) + r")\s*\(")
# a floating literal: digits with a point and/or an exponent, not part of an identifier
_LIT = r"(?:\d+\.\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)"
_LIT_RE = re.compile(r"(?<![\w.])(" + _LIT + r")(?![\w.])")
_DIV_LIT_RE = re.compile(r"/\s*(" + _LIT + r")F(?![\w.])")
_DIV_RE = re.compile(r"(?<![/*])/(?![/*])")


def float_literal(x: float) -> str:
    """The shortest decimal that rounds to float32(x), with an F suffix."""
    f = np.float32(x)
    if not np.isfinite(f):
        raise ValueError(f"literal {x!r} is not finite in single precision")
    s = np.format_float_positional(f, unique=True, trim="0") if abs(f) >= 1e-4 or f == 0 else None
    if s is None or len(s) > 12:
        s = np.format_float_scientific(f, unique=True, trim="0")
    if s.endswith("."):
        s += "0"
    if "." not in s and "e" not in s:
        s += ".0"
    return s + "F"


def float_literals(v: Any) -> str:
    """The entries of ``v`` (any shape, row by row) as :func:`float_literal`, comma-separated."""
    return ", ".join(float_literal(float(x)) for x in np.asarray(v, float).ravel())


def floatify(src: str) -> str:
    """Steps 1-3 of the module docstring on generated C text (comments included: they
    may show double literals, harmlessly rewritten too)."""
    src = _MATH_RE.sub(lambda m: f"{m.group(1)}f(", src)
    src = _LIT_RE.sub(lambda m: float_literal(float(m.group(1))), src)

    def recip(m: re.Match[str]) -> str:
        v = float(m.group(1))
        if v == 0:
            return m.group(0)
        return "*" + float_literal(1.0 / v)

    return _DIV_LIT_RE.sub(recip, src)


_ASSIGN_RE = re.compile(r"^(\s*)(a\d+)=(.*);\s*$")
_DIV_VAR_RE = re.compile(r"/(a\d+)(?![\w])")
_CONST_RE = re.compile(r"^-?" + _LIT + r"F$")


def constant_divisors(src: str) -> str:
    """A division by a work variable that holds a literal (CasADi writes ``a17=2.0F;``
    then ``a16=(a16/a17);``) becomes a multiplication by the literal's reciprocal. The
    code is straight-line: a variable holds the literal from its assignment to its next
    one (tracked statement by statement, per function)."""
    out = []
    const: dict[str, float] = {}
    for line in src.split("\n"):
        if line.startswith(("static int casadi_f", "}")):
            const.clear()
        m = _ASSIGN_RE.match(line)
        if m:
            expr = m.group(3)
            for d in set(_DIV_VAR_RE.findall(expr)):
                if const.get(d):
                    expr = re.sub(rf"/{d}(?![\w])", "*" + float_literal(1.0 / const[d]), expr)
            line = f"{m.group(1)}{m.group(2)}={expr};"
            if _CONST_RE.match(expr):
                const[m.group(2)] = float(expr[:-1])
            else:
                const.pop(m.group(2), None)
        out.append(line)
    return "\n".join(out)


def shared_reciprocals(src: str) -> str:
    """Divisions by the same value of a work variable, two or more times, become one
    reciprocal and multiplications (CasADi simplifies x * (1/d) back into x/d, so this is
    done on the generated text). The code is straight-line: a variable's value changes
    only at its assignments, which are tracked statement by statement."""
    lines = src.split("\n")
    version: dict[str, int] = {}
    uses: dict[tuple[str, int], list[int]] = {}
    for i, line in enumerate(lines):
        m = _ASSIGN_RE.match(line)
        if not m:
            if line.startswith(("static int casadi_f", "}")):
                version.clear()
            continue
        for d in _DIV_VAR_RE.findall(m.group(3)):
            uses.setdefault((d, version.get(d, 0)), []).append(i)
        version[m.group(2)] = version.get(m.group(2), 0) + 1
    inserts: dict[int, list[str]] = {}
    replace: dict[int, list[tuple[str, str]]] = {}
    k = 0
    for (d, _), at in uses.items():
        if len(at) < 2:  # at: one entry per division by this version of d
            continue
        r = f"aerobat_r{k}"
        k += 1
        first = min(at)
        indent = _ASSIGN_RE.match(lines[first]).group(1)  # type: ignore[union-attr]
        inserts.setdefault(first, []).append(f"{indent}casadi_real {r}=(1.0F/{d});")
        for i in set(at):
            replace.setdefault(i, []).append((d, r))
    out = []
    for i, line in enumerate(lines):
        out += inserts.get(i, [])
        for d, r in replace.get(i, []):
            line = re.sub(rf"/{d}(?![\w])", f"*{r}", line)
        out.append(line)
    return "\n".join(out)


_ARG_READ_RE = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
_RES_WRITE_RE = re.compile(r"if \(res\[(\d+)\]!=0\) (res\[\1\]\[\d+\]=)")


def direct_io(src: str) -> str:
    """Step 5 of the module docstring: ``arg[i]? arg[i][k] : 0`` becomes ``arg[i][k]`` and
    ``if (res[i]!=0) res[i][k]=...`` becomes ``res[i][k]=...``."""
    return _RES_WRITE_RE.sub(r"\2", _ARG_READ_RE.sub(r"arg[\1][\2]", src))


def count_divisions(src: str) -> int:
    """Division operators left in the code of the functions (comments stripped)."""
    code = re.sub(r"/\*.*?\*/", "", src, flags=re.S)
    code = re.sub(r"//[^\n]*", "", code)
    return len(_DIV_RE.findall(code))


# CasADi's helpers call the C99 library functions (a call with NaN handling each, one per
# clip of the allocation): inline versions with the same C99
# semantics (a NaN argument yields the other one)
_CASADI_FMAX = """casadi_real casadi_fmax(casadi_real x, casadi_real y) {
/* Pre-c99 compatibility */
#if __STDC_VERSION__ < 199901L
  return x>y ? x : y;
#else
  return fmaxf(x, y);
#endif
}"""
_CASADI_FMIN = _CASADI_FMAX.replace("fmax", "fmin").replace("x>y", "x<y")
_INLINE_FMAX = """static inline casadi_real casadi_fmax(casadi_real x, casadi_real y) {
  return (x > y || y != y) ? x : y; /* C99 fmaxf, inline */
}"""
_INLINE_FMIN = """static inline casadi_real casadi_fmin(casadi_real x, casadi_real y) {
  return (x < y || y != y) ? x : y; /* C99 fminf, inline */
}"""


@dataclass(frozen=True)
class GeneratedC:
    """The generated C of a set of Functions: ``source`` and ``header`` text, and per
    function its work sizes (``work``: sz_arg, sz_res, sz_iw, sz_w) and its divisions and
    square roots (``ops``)."""

    source: str
    header: str
    work: dict[str, dict[str, int]]  # per function: sz_arg, sz_res, sz_iw, sz_w
    ops: dict[str, dict[str, int]]  # per function: divisions, square_roots


def renamed(f: ca.Function, name: str) -> ca.Function:
    """``f`` under another name (its expression graph expanded to SX)."""
    ins = f.sx_in()
    return ca.Function(name, ins, f.call(ins), f.name_in(), f.name_out())


_EXPORT_RE = re.compile(r"^CASADI_SYMBOL_EXPORT [^\n(]*?\b(\w+)\([^)]*\)\s*\{", re.M)
_SPARSITY_RE = re.compile(r"^static const casadi_int (casadi_s\d+)\[\d+\] = \{[^}]*\};\n", re.M)


def strip_api(src: str, hdr: str, entries: list[str]) -> tuple[str, str]:
    """Source and header without CasADi's standard API functions (the module docstring, 6)
    other than ``entries`` and their ``*_work``, and without the sparsity arrays only they
    read (an unused static array is a warning, an error with -Werror)."""
    keep = set(entries) | {f"{e}_work" for e in entries}
    dropped: list[str] = []
    out, pos = [], 0
    for m in _EXPORT_RE.finditer(src):
        if m.start() < pos or m.group(1) in keep:
            continue
        head_end = src.index("\n", m.end() - 1)
        one_line = src[m.end() : head_end].rstrip().endswith("}")
        end = head_end + 1 if one_line else src.index("\n}\n", m.end()) + 3
        out.append(src[pos : m.start()])
        pos = end
        dropped.append(m.group(1))
    src = re.sub(r"\n{3,}", "\n\n", "".join(out) + src[pos:])
    for m in list(_SPARSITY_RE.finditer(src)):
        if len(re.findall(rf"\b{m.group(1)}\b", src)) <= 2:  # its #define and its definition
            src = src.replace(m.group(0), "")
    gone = re.compile(r"^[^\n]*\b(?:" + "|".join(map(re.escape, dropped)) + r")\([^\n]*\n", re.M)
    return src, gone.sub("", hdr) if dropped else hdr


def generate(functions: list[ca.Function], name: str, banner: str, float_pass: bool = True) -> GeneratedC:
    """C source and header of ``functions`` in single precision (module docstring).
    ``float_pass=False`` gives CasADi's own float output (the baseline of the benchmark)."""
    opts: dict[str, Any] = {"casadi_real": "float", "casadi_int": "int", "with_header": True}
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{name}.c", opts)
        for f in functions:
            cg.add(f)
        cg.generate(tmp + "/")
        src = Path(tmp, f"{name}.c").read_text()
        hdr = Path(tmp, f"{name}.h").read_text()
    if float_pass:
        src = floatify(src)
        src = constant_divisors(src)
        src = shared_reciprocals(src)
        src = src.replace(_CASADI_FMAX, _INLINE_FMAX).replace(_CASADI_FMIN, _INLINE_FMIN)
        src = direct_io(src)
        src = src.replace(
            "casadi_real casadi_sq(casadi_real x) {", "static inline casadi_real casadi_sq(casadi_real x) {"
        )
    # CasADi's evaluation functions take (arg, res, iw, w, mem) whether they use them or not
    src = re.sub(
        r"(static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, "
        r"casadi_real\* w, int mem\) \{\n)",
        r"\1  (void)iw; (void)w; (void)mem;\n",
        src,
    )
    src = re.sub(r"(CASADI_SYMBOL_EXPORT void \w+_release\(int mem\) \{\n)", r"\1  (void)mem;\n", src)
    if float_pass:
        src, hdr = strip_api(src, hdr, [f.name() for f in functions])
    work = {
        f.name(): {"sz_arg": f.sz_arg(), "sz_res": f.sz_res(), "sz_iw": f.sz_iw(), "sz_w": f.sz_w()} for f in functions
    }
    ops = {f.name(): operation_counts(src, f.name()) for f in functions}
    return GeneratedC(banner + src, banner + hdr, work, ops)


def _body(src: str, name: str) -> str:
    """The evaluation function of generated function ``name``, from the comment CasADi
    writes above it (``/* name:(...)->(...) */``) to its closing brace."""
    m = re.search(r"/\* " + re.escape(name) + r":\(.*?\*/\nstatic int casadi_f\d+\(.*?\n\}\n", src, re.S)
    if not m:
        raise ValueError(f"generated function {name!r} not found in the source")
    return m.group(0)


def in_place_safe(src: str, name: str, arg: int, res: int, offset: int = 0) -> bool:
    """Whether generated function ``name`` may write its result ``res`` over its argument
    ``arg`` (the same array passed as both; ``offset``: the result's entry k over the
    argument's entry offset + k): in the order of the code, no entry of the argument is
    read after the entry of the result over it was written. CasADi's code reads the
    arguments into locals as it goes, so the order of the text is the order of the
    accesses."""
    access = re.compile(rf"\barg\[{arg}\]\[(\d+)\]|\bres\[{res}\]\[(\d+)\]\s*=(?!=)")
    written: set[int] = set()
    for m in access.finditer(_body(src, name).split("*/", 1)[1]):
        if m.group(1) is not None:
            if int(m.group(1)) in written:
                return False
        else:
            written.add(offset + int(m.group(2)))
    return True


def operation_counts(src: str, name: str) -> dict[str, int]:
    """Divisions and square roots in the body of generated function ``name`` (CasADi
    writes ``/* name:(...)->(...) */`` above each evaluation function)."""
    body = _body(src, name)
    return {"divisions": count_divisions(body.split("*/", 1)[1]), "square_roots": body.count("sqrtf(")}
