"""A small, safe expression language for functions of one variable.

The command line takes functions as text (``--function "x**3 + x**2"``,
``--curve "t*cos(t)" "t*sin(t)"``).  Such text is never given to ``eval``: it
is parsed by :func:`ast.parse` and the syntax tree is walked against a
whitelist, then translated into a tiny tree of our own that is evaluated with
numpy (vectorised) and can be differentiated symbolically.

The language
------------
* numbers (``2``, ``0.5``, ``1e-3``), the variable (``x``, or ``t`` for
  curves), the constants ``pi`` and ``e``;
* ``+ - * / **`` (binary), unary ``+`` and ``-``, parentheses;
* the functions ``exp log sqrt sin cos tan sinh cosh tanh abs`` of one
  argument.

Everything else (attribute access, subscripts, other names, keyword
arguments, comparisons, ``^``, strings, lambdas ...) raises a
:class:`~sketchwb_core.bspline.CurveError` that names the offending construct; nothing
is evaluated then.  All arithmetic is in floating point (so ``9**9**9`` is
``inf``, not a hang), and evaluation never raises for a bad value: ``log(-1)``
gives ``nan`` and callers check finiteness.

Examples
--------
>>> f = parse_expression("x**3 + x**2")
>>> float(f(2.0)), float(f.derivative()(2.0)), float(f.derivative(2)(2.0))
(12.0, 16.0, 14.0)
"""

from __future__ import annotations

import ast
import math
import warnings
from typing import Any, Callable, Union

import numpy as np

from .bspline import CurveError
from .checks import whole_number

__all__ = ["Expression", "parse_expression", "FUNCTIONS", "CONSTANTS", "MAX_LENGTH"]

#: Functions of the language and their numpy implementations.
FUNCTIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "exp": np.exp,
    "log": np.log,
    "sqrt": np.sqrt,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "sinh": np.sinh,
    "cosh": np.cosh,
    "tanh": np.tanh,
    "abs": np.abs,
}
#: Used only inside derivatives (d|u|/du = sign(u)); not part of the language.
_INTERNAL_FUNCTIONS = {"sign": np.sign}

CONSTANTS = {"pi": math.pi, "e": math.e}

#: Longest formula accepted (characters) and deepest syntax tree.
MAX_LENGTH = 2000
MAX_DEPTH = 60

_BINOPS = {ast.Add: "add", ast.Sub: "sub", ast.Mult: "mul", ast.Div: "div", ast.Pow: "pow"}
_REFUSED_BINOPS = {
    ast.BitXor: "'^' (bitwise xor; write ** for a power)",
    ast.Mod: "'%' (modulo)",
    ast.FloorDiv: "'//' (floor division)",
    ast.MatMult: "'@' (matrix product)",
    ast.BitAnd: "'&'",
    ast.BitOr: "'|'",
    ast.LShift: "'<<'",
    ast.RShift: "'>>'",
}

# The internal tree: tuples ("const", v) | ("var",) | ("neg", a) | (op, a, b) for
# op in add/sub/mul/div/pow | ("call", name, a).
Node = tuple


class Expression:
    """A parsed formula: call it on numbers or arrays, differentiate it.

    Parameters
    ----------
    source : str
        The formula as written (or as rendered, for a derivative).
    variable : str
        The name of the variable (``"x"`` or ``"t"``).

    Use :func:`parse_expression` to build one from text.
    """

    __slots__ = ("source", "variable", "_tree")

    def __init__(self, source: str, variable: str, tree: Node):
        self.source = source
        self.variable = variable
        self._tree = tree

    def __call__(self, x: Any) -> np.ndarray:
        xx = np.asarray(x, dtype=float)
        with np.errstate(all="ignore"):
            val = _evaluate(self._tree, xx)
            return np.asarray(val + np.zeros_like(xx), dtype=float)

    def derivative(self, order: int = 1) -> "Expression":
        """The ``order``-th derivative, by the rules of calculus (no rounding error)."""
        order = whole_number(order, "the derivative order", minimum=0)
        tree = self._tree
        for _ in range(order):
            tree = _differentiate(tree)
        return Expression(_render(tree, self.variable), self.variable, tree)

    @property
    def is_constant(self) -> bool:
        """True when the formula does not use the variable."""
        return not _uses_variable(self._tree)

    def __repr__(self) -> str:
        return f"Expression({self.source!r}, variable={self.variable!r})"

    def __str__(self) -> str:
        return self.source


def parse_expression(text: str, variable: str = "x") -> Expression:
    """Parse a formula of the safe language (see the module docstring).

    Parameters
    ----------
    text : str
        The formula, e.g. ``"x**3 + x**2"`` or ``"t*cos(t)"``.
    variable : str
        The variable's name; any other name except ``pi``, ``e`` and the
        functions is refused.

    Raises
    ------
    CurveError
        For a formula that is not of the language, naming the construct.
    """
    if not isinstance(text, str):
        raise CurveError(f"a formula must be text, got {type(text).__name__}")
    if not variable.isidentifier() or variable in FUNCTIONS or variable in CONSTANTS:
        raise CurveError(f"cannot use {variable!r} as the variable of a formula")
    src = text.strip()
    if not src:
        raise CurveError("the formula is empty")
    if len(src) > MAX_LENGTH:
        raise CurveError(f"the formula is too long ({len(src)} characters, at most {MAX_LENGTH})")
    try:
        with warnings.catch_warnings():  # e.g. "invalid escape sequence" inside a string literal
            warnings.simplefilter("ignore")
            root = ast.parse(src, mode="eval")
    except SyntaxError as err:
        where = f" at column {err.offset}" if err.offset else ""
        shown = src if len(src) <= 60 else src[:57] + "..."
        raise CurveError(f"cannot parse the formula {shown!r}{where}: {err.msg}") from None
    except (ValueError, RecursionError, MemoryError) as err:  # null bytes, absurd nesting
        raise CurveError(f"cannot parse the formula: {err or type(err).__name__}") from None
    tree = _fold(_Translator(variable).translate(root.body, 0))
    return Expression(src, variable, tree)


# --------------------------------------------------------------- translation
class _Translator:
    def __init__(self, variable: str):
        self.variable = variable

    def translate(self, node: ast.AST, depth: int) -> Node:
        if depth > MAX_DEPTH:
            raise CurveError(f"the formula is nested too deeply (more than {MAX_DEPTH} levels)")
        d = depth + 1
        if isinstance(node, ast.Constant):
            v = node.value
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise CurveError(f"only numbers are allowed as constants, not {v!r}")
            return ("const", float(v))
        if isinstance(node, ast.Name):
            return self._name(node.id)
        if isinstance(node, ast.BinOp):
            op = type(node.op)
            if op in _BINOPS:
                return (_BINOPS[op], self.translate(node.left, d), self.translate(node.right, d))
            what = _REFUSED_BINOPS.get(op, f"the operator {op.__name__}")
            raise CurveError(f"{what} is not allowed in a formula; use + - * / **")
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return ("neg", self.translate(node.operand, d))
            if isinstance(node.op, ast.UAdd):
                return self.translate(node.operand, d)
            raise CurveError(f"the unary operator {type(node.op).__name__} is not allowed in a formula")
        if isinstance(node, ast.Call):
            return self._call(node, d)
        if isinstance(node, ast.Attribute):
            raise CurveError(f"attribute access ('.{node.attr}') is not allowed in a formula")
        if isinstance(node, ast.Subscript):
            raise CurveError("subscripts ('[...]') are not allowed in a formula")
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            raise CurveError("comparisons and logical operators are not allowed in a formula")
        raise CurveError(f"{_describe(node)} is not allowed in a formula")

    def _name(self, name: str) -> Node:
        if name == self.variable:
            return ("var",)
        if name in CONSTANTS:
            return ("const", CONSTANTS[name])
        if name in FUNCTIONS:
            raise CurveError(f"{name!r} is a function: write {name}(...)")
        other = "t" if self.variable == "x" else "x"
        if name == other:
            raise CurveError(f"unknown name {name!r}: the variable of this formula is {self.variable!r}")
        raise CurveError(
            f"the name {name!r} is not allowed in a formula; known names: {self.variable}, pi, e, "
            + ", ".join(FUNCTIONS)
        )

    def _call(self, node: ast.Call, depth: int) -> Node:
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute):
                raise CurveError(f"attribute access ('.{node.func.attr}') is not allowed in a formula")
            raise CurveError(f"only named functions can be called, not {_describe(node.func)}")
        name = node.func.id
        if name not in FUNCTIONS:
            raise CurveError(
                f"the function {name!r} is not allowed in a formula; allowed: " + ", ".join(FUNCTIONS)
            )
        if node.keywords:
            raise CurveError(f"{name}() takes no keyword arguments")
        if len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
            raise CurveError(f"{name}() takes exactly one argument, got {len(node.args)}")
        return ("call", name, self.translate(node.args[0], depth))


def _describe(node: ast.AST) -> str:
    names = {
        "Lambda": "a lambda",
        "IfExp": "a conditional expression",
        "ListComp": "a comprehension",
        "GeneratorExp": "a generator",
        "List": "a list",
        "Tuple": "a tuple",
        "Dict": "a dict",
        "Set": "a set",
        "Starred": "a starred expression",
        "NamedExpr": "an assignment expression (':=')",
        "JoinedStr": "an f-string",
        "Await": "await",
        "Yield": "yield",
    }
    kind = type(node).__name__
    return names.get(kind, f"the construct {kind}")


# ---------------------------------------------------------------- evaluation
def _evaluate(node: Node, x: np.ndarray) -> Union[np.ndarray, float]:
    kind = node[0]
    if kind == "const":
        return node[1]
    if kind == "var":
        return x
    if kind == "neg":
        return -np.asarray(_evaluate(node[1], x), dtype=float)
    if kind == "call":
        fn = FUNCTIONS.get(node[1]) or _INTERNAL_FUNCTIONS[node[1]]
        return fn(np.asarray(_evaluate(node[2], x), dtype=float))
    a = np.asarray(_evaluate(node[1], x), dtype=float)
    b = np.asarray(_evaluate(node[2], x), dtype=float)
    if kind == "add":
        return a + b
    if kind == "sub":
        return a - b
    if kind == "mul":
        return a * b
    if kind == "mulz":  # a product that is 0 wherever the first factor is 0 (0 * nan = 0)
        with np.errstate(invalid="ignore"):
            return np.where(a == 0.0, 0.0, a * b)
    if kind == "div":
        return np.divide(a, b)
    return np.power(a, b)  # "pow"


def _fold(node: Node) -> Node:
    """Replace every subtree that does not use the variable by its value."""
    if node[0] in ("const", "var"):
        return node
    if not _uses_variable(node):
        with np.errstate(all="ignore"):
            return ("const", float(_evaluate(node, np.zeros(()))))
    return tuple(_fold(c) if isinstance(c, tuple) else c for c in node)


def _uses_variable(node: Node) -> bool:
    if node[0] == "var":
        return True
    if node[0] == "const":
        return False
    return any(_uses_variable(c) for c in node[1:] if isinstance(c, tuple))


# ----------------------------------------------------------- differentiation
_ZERO, _ONE = ("const", 0.0), ("const", 1.0)


def _c(v: float) -> Node:
    return ("const", float(v))


def _is(node: Node, v: float) -> bool:
    return node[0] == "const" and node[1] == v


def _add(a: Node, b: Node) -> Node:
    if _is(a, 0.0):
        return b
    if _is(b, 0.0):
        return a
    if a[0] == "const" and b[0] == "const":
        return _c(a[1] + b[1])
    return ("add", a, b)


def _sub(a: Node, b: Node) -> Node:
    if _is(b, 0.0):
        return a
    if _is(a, 0.0):
        return _neg(b)
    if a[0] == "const" and b[0] == "const":
        return _c(a[1] - b[1])
    return ("sub", a, b)


def _neg(a: Node) -> Node:
    if a[0] == "const":
        return _c(-a[1])
    if a[0] == "neg":
        return a[1]
    return ("neg", a)


def _mul(a: Node, b: Node) -> Node:
    if _is(a, 0.0) or _is(b, 0.0):
        return _ZERO
    if _is(a, 1.0):
        return b
    if _is(b, 1.0):
        return a
    if a[0] == "const" and b[0] == "const":
        return _c(a[1] * b[1])
    return ("mul", a, b)


def _div(a: Node, b: Node) -> Node:
    if _is(a, 0.0):
        return _ZERO
    if _is(b, 1.0):
        return a
    return ("div", a, b)


def _pow(a: Node, b: Node) -> Node:
    if _is(b, 1.0):
        return a
    if _is(b, 0.0):
        return _ONE
    return ("pow", a, b)


def _fn(name: str, a: Node) -> Node:
    return ("call", name, a)


def _differentiate(node: Node) -> Node:
    """d/dx of the tree, with light simplification (0 and 1 folded away)."""
    kind = node[0]
    if kind == "const":
        return _ZERO
    if kind == "var":
        return _ONE
    if kind == "neg":
        return _neg(_differentiate(node[1]))
    if kind == "mulz":  # product rule, each term zero where its first factor is
        a, b = node[1], node[2]
        da, db = _differentiate(a), _differentiate(b)
        left = _ZERO if _is(da, 0.0) else ("mulz", da, b)
        right = _ZERO if _is(db, 0.0) else ("mulz", a, db)
        return _add(left, right)
    if kind in ("add", "sub", "mul", "div", "pow"):
        a, b = node[1], node[2]
        da, db = _differentiate(a), _differentiate(b)
        if kind == "add":
            return _add(da, db)
        if kind == "sub":
            return _sub(da, db)
        if kind == "mul":
            return _add(_mul(da, b), _mul(a, db))
        if kind == "div":  # (a/b)' = a'/b - a b'/b^2
            return _sub(_div(da, b), _div(_mul(a, db), _pow(b, _c(2.0))))
        # pow
        if b[0] == "const":  # (a^c)' = a' c a^(c-1), 0 where a' is (a locally constant root of a)
            outer = _mul(b, _pow(a, _c(b[1] - 1.0)))
            return outer if _is(da, 1.0) else ("mulz", da, outer)
        if a[0] == "const":  # (c^b)' = c^b log(c) b'; 0^b = 0 where defined
            if a[1] == 0.0:
                return _ZERO
            if a[1] < 0.0:  # real only where b is a whole number: locally constant, so 0 (nan where c^b is)
                return ("mul", node, _ZERO)
            return _mul(_mul(node, _c(math.log(a[1]))), db)
        # general: (a^b)' = a^b (b' log a + b a'/a); the log term is 0 where
        # b' is (so x**(x/x) at x < 0 differentiates like x**1)
        log_term = _ZERO if _is(db, 0.0) else ("mulz", db, _fn("log", a))
        return _mul(node, _add(log_term, _div(_mul(b, da), a)))
    # call
    name, a = node[1], node[2]
    da = _differentiate(a)
    if _is(da, 0.0):
        return _ZERO
    if name == "exp":
        outer = node
    elif name == "log":
        return _div(da, a)
    elif name == "sqrt":  # a' / (2 sqrt a), 0 where a' is (sqrt of a locally constant 0)
        return ("mulz", da, _div(_ONE, _mul(_c(2.0), node)))
    elif name == "sin":
        outer = _fn("cos", a)
    elif name == "cos":
        outer = _neg(_fn("sin", a))
    elif name == "tan":
        outer = _add(_ONE, _pow(node, _c(2.0)))
    elif name == "sinh":
        outer = _fn("cosh", a)
    elif name == "cosh":
        outer = _fn("sinh", a)
    elif name == "tanh":
        outer = _sub(_ONE, _pow(node, _c(2.0)))
    elif name == "abs":
        outer = _fn("sign", a)
    elif name == "sign":
        return _ZERO
    else:  # pragma: no cover - the translator admits no other name
        raise CurveError(f"cannot differentiate {name}")
    return _mul(outer, da)


# ----------------------------------------------------------------- rendering
def _render(node: Node, var: str) -> str:
    kind = node[0]
    if kind == "const":
        v = node[1]
        return repr(v) if v >= 0 else f"({v!r})"
    if kind == "var":
        return var
    if kind == "neg":
        return f"(-{_render(node[1], var)})"
    if kind == "call":
        return f"{node[1]}({_render(node[2], var)})"
    sym = {"add": "+", "sub": "-", "mul": "*", "mulz": "*", "div": "/", "pow": "**"}[kind]
    return f"({_render(node[1], var)} {sym} {_render(node[2], var)})"
