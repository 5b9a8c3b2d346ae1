"""The safe expression language: what it accepts, what it refuses, and its calculus."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sketchwb_core.bspline import CurveError
from sketchwb_core.expr import FUNCTIONS, MAX_LENGTH, parse_expression

# ------------------------------------------------------------------ oracle
# Expression trees of the test's own, rendered to text, evaluated with the math
# module (scalar, independent of sketchwb_core.expr's numpy evaluator).
MATH = {
    "exp": math.exp, "log": math.log, "sqrt": math.sqrt, "sin": math.sin, "cos": math.cos,
    "tan": math.tan, "sinh": math.sinh, "cosh": math.cosh, "tanh": math.tanh, "abs": abs,
}
# derivatives of the functions, for the oracle's own differentiation check
DMATH = {
    "exp": math.exp, "log": lambda u: 1 / u, "sqrt": lambda u: 0.5 / math.sqrt(u), "sin": math.cos,
    "cos": lambda u: -math.sin(u), "tan": lambda u: 1 / math.cos(u) ** 2, "sinh": math.cosh,
    "cosh": math.sinh, "tanh": lambda u: 1 - math.tanh(u) ** 2, "abs": lambda u: math.copysign(1.0, u),
}


def oracle(tree, x: float) -> float:
    kind = tree[0]
    if kind == "num":
        return tree[1]
    if kind == "x":
        return x
    if kind == "pi":
        return math.pi
    if kind == "e":
        return math.e
    if kind == "neg":
        return -oracle(tree[1], x)
    if kind == "call":
        return MATH[tree[1]](oracle(tree[2], x))
    a, b = oracle(tree[1], x), oracle(tree[2], x)
    if kind == "+":
        return a + b
    if kind == "-":
        return a - b
    if kind == "*":
        return a * b
    if kind == "/":
        return a / b
    r = a**b
    if isinstance(r, complex):
        raise ValueError("complex power")
    return r


def safe_oracle(tree, x: float) -> float:
    try:
        v = float(oracle(tree, x))
    except (ValueError, ZeroDivisionError, OverflowError):
        return math.nan
    return v


def render(tree) -> str:
    kind = tree[0]
    if kind == "num":
        return repr(tree[1])
    if kind in ("x", "pi", "e"):
        return kind
    if kind == "neg":
        return f"-({render(tree[1])})"
    if kind == "call":
        return f"{tree[1]}( {render(tree[2])} )"
    return f"({render(tree[1])}){kind}({render(tree[2])})"


leaves = st.one_of(
    st.floats(min_value=0.0, max_value=10.0, allow_nan=False).map(lambda v: ("num", round(v, 3))),
    st.just(("x",)),
    st.sampled_from([("pi",), ("e",)]),
)


def extend(children):
    return st.one_of(
        st.tuples(st.sampled_from(["+", "-", "*", "/", "**"]), children, children).map(lambda t: (t[0], t[1], t[2])),
        children.map(lambda c: ("neg", c)),
        st.tuples(st.sampled_from(sorted(MATH)), children).map(lambda t: ("call", t[0], t[1])),
    )


trees = st.recursive(leaves, extend, max_leaves=8)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(trees, st.floats(min_value=-3.0, max_value=3.0, allow_nan=False))
def test_evaluation_matches_an_independent_scalar_evaluator(tree, x):
    expected = safe_oracle(tree, x)
    assume(math.isfinite(expected) and abs(expected) < 1e12)
    got = parse_expression(render(tree))(np.array([x, x]))
    assert got.shape == (2,)
    assert np.allclose(got, expected, rtol=1e-9, atol=1e-12)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(trees, st.floats(min_value=-2.0, max_value=2.0, allow_nan=False).filter(lambda v: abs(v) >= 1e-3))
def test_derivative_matches_finite_differences(tree, x):
    # (|x| >= 1e-3: near 0, formulas like (x/x)' = 1/x - x/x**2 cancel catastrophically, as they must)
    f0 = safe_oracle(tree, x)
    assume(math.isfinite(f0) and abs(f0) < 1e6)
    h = 1e-5 * (1 + abs(x))
    vals = [safe_oracle(tree, x + k * h) for k in (-2, -1, 1, 2)]
    assume(all(math.isfinite(v) for v in vals))
    fd1 = (vals[2] - vals[1]) / (2 * h)
    fd2 = (vals[3] - vals[0]) / (4 * h)
    fwd, bwd = (vals[2] - f0) / h, (f0 - vals[1]) / h
    # smooth there: two step sizes and both sides agree (no kink, pole or branch cut nearby)
    assume(abs(fd1 - fd2) <= 1e-5 * (1 + abs(fd1)))
    assume(abs(fwd - bwd) <= 1e-3 * (1 + abs(fd1)))
    d = parse_expression(render(tree)).derivative()(x)
    assert math.isfinite(float(d))
    assert abs(float(d) - fd1) <= 1e-4 * (1 + abs(fd1))


@pytest.mark.parametrize(
    "text, value, d1, d2",
    [
        ("x**3 + x**2", 12.0, 16.0, 14.0),
        ("2*x - 3", 1.0, 2.0, 0.0),
        ("exp(x) * sin(x)", math.exp(2) * math.sin(2), math.exp(2) * (math.sin(2) + math.cos(2)), 2 * math.exp(2) * math.cos(2)),
        ("x**x", 4.0, 4.0 * (math.log(2) + 1), 4.0 * (math.log(2) + 1) ** 2 + 2.0),
        ("abs(x - 3)", 1.0, -1.0, 0.0),
        ("x**2 - sqrt(x - abs(x))", 4.0, 4.0, 2.0),
        ("x + (x - abs(x))**0.5", 2.0, 1.0, 0.0),
        ("sqrt(x) / x", 2**-0.5, -0.5 * 2**-1.5, 0.75 * 2**-2.5),
        ("tanh(x) + cosh(x) - sinh(x)", math.tanh(2) + math.exp(-2), 1 - math.tanh(2) ** 2 - math.exp(-2),
         -2 * math.tanh(2) * (1 - math.tanh(2) ** 2) + math.exp(-2)),
        ("log(x) + tan(x)", math.log(2) + math.tan(2), 0.5 + 1 / math.cos(2) ** 2,
         -0.25 + 2 * math.tan(2) / math.cos(2) ** 2),
        ("-x + +x - -pi + e", math.pi + math.e, 0.0, 0.0),
    ],
)
def test_known_values_and_derivatives(text, value, d1, d2):
    f = parse_expression(text)
    assert float(f(2.0)) == pytest.approx(value, rel=1e-13, abs=1e-15)
    assert float(f.derivative()(2.0)) == pytest.approx(d1, rel=1e-12, abs=1e-14)
    assert float(f.derivative(2)(2.0)) == pytest.approx(d2, rel=1e-12, abs=1e-13)


def test_vectorised_and_constant_broadcast():
    x = np.linspace(-1, 1, 7).reshape(7, 1)
    assert parse_expression("3")(x).shape == (7, 1)
    assert np.all(parse_expression("2*pi")(x) == 2 * math.pi)
    assert parse_expression("pi").is_constant and not parse_expression("x*0").is_constant
    c = parse_expression("t*cos(t)", "t")
    t = np.linspace(0, 6, 50)
    assert np.allclose(c(t), t * np.cos(t), rtol=0, atol=1e-15)
    assert np.allclose(c.derivative()(t), np.cos(t) - t * np.sin(t), atol=1e-14)


def test_bad_values_give_nan_not_exceptions():
    with np.errstate(all="raise"):
        assert np.isnan(parse_expression("log(x)")(-1.0))
        assert np.isnan(parse_expression("sqrt(x)")(-1.0))
        assert np.isinf(parse_expression("1/x")(0.0))
        assert np.isnan(parse_expression("x**0.5")(-2.0))
    t0 = time.perf_counter()
    assert np.isinf(parse_expression("9**9**9")(1.0))  # floats throughout: no giant integer
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize(
    "text, match",
    [
        ("__import__('os').system('true')", r"attribute access \('\.system'\)"),
        ("__import__('os')", r"function '__import__' is not allowed"),
        ("x.__class__", r"attribute access \('\.__class__'\)"),
        ("(1).real", r"attribute access"),
        ("os", r"the name 'os' is not allowed"),
        ("t + 1", r"unknown name 't': the variable of this formula is 'x'"),
        ("np.sin(x)", r"attribute access \('\.sin'\)"),
        ("sin", r"'sin' is a function"),
        ("eval('1')", r"function 'eval' is not allowed"),
        ("open('f')", r"function 'open' is not allowed"),
        ("x^2", r"'\^'.*write \*\* for a power"),
        ("x % 2", r"modulo"),
        ("x // 2", r"floor division"),
        ("x[0]", r"subscripts"),
        ("x < 1", r"comparisons"),
        ("x and 1", r"comparisons and logical"),
        ("lambda: 1", r"a lambda"),
        ("1 if x else 2", r"conditional"),
        ("[x]", r"a list"),
        ("(x, x)", r"a tuple"),
        ("'abc'", r"only numbers"),
        ("True", r"only numbers"),
        ("1j", r"only numbers"),
        ("sin(x, 2)", r"exactly one argument"),
        ("sin()", r"exactly one argument"),
        ("sin(*[x])", r"exactly one argument|a list"),
        ("sin(x=1)", r"no keyword"),
        ("(y := 2)", r"assignment expression"),
        ("f'{x}'", r"f-string"),
        ("~x", r"unary operator"),
        ("x +", r"cannot parse"),
        ("", r"empty"),
        ("   ", r"empty"),
        ("x\0", r"cannot parse"),
        ("(" * 300 + "x" + ")" * 300, r"cannot parse|nested too deeply"),
        ("-" * 100 + "x", r"nested too deeply"),
        ("x+" * 1500 + "x", r"too long"),
    ],
)
def test_refused_constructs_name_the_problem(text, match):
    with pytest.raises(CurveError, match=match):
        parse_expression(text)


def test_refuses_odd_variables_and_non_text():
    with pytest.raises(CurveError, match="must be text"):
        parse_expression(3)  # type: ignore[arg-type]
    with pytest.raises(CurveError, match="cannot use 'sin'"):
        parse_expression("x", variable="sin")
    with pytest.raises(CurveError, match="unknown name 'x'"):
        parse_expression("x + 1", "t")


_alphabet = "x+-*/().,_'\"[]{}:;=<>!@#$%^&|~ 0123456789eEpisnocaxtlbqrgdhmu\\\n"


@settings(max_examples=400, deadline=None)
@given(st.text(alphabet=_alphabet, max_size=40))
def test_any_text_is_parsed_or_refused_with_a_curve_error(text):
    """No text can raise anything but CurveError, and no text reaches Python's eval."""
    import builtins

    calls = []
    real_eval, real_exec = builtins.eval, builtins.exec
    builtins.eval = lambda *a, **k: calls.append(a) or real_eval(*a, **k)
    builtins.exec = lambda *a, **k: calls.append(a) or real_exec(*a, **k)
    try:
        try:
            f = parse_expression(text)
        except CurveError:
            return
        v = f(np.array([0.5, 1.5]))
        assert v.shape == (2,)
    finally:
        builtins.eval, builtins.exec = real_eval, real_exec
    assert not calls


def test_functions_listed_are_the_documented_ones():
    assert sorted(FUNCTIONS) == sorted(["exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh", "abs"])
    assert MAX_LENGTH >= 1000


def test_power_with_a_constant_valued_exponent_at_a_negative_base():
    # found by hypothesis: (x**(x/x))' at x = -1 is 1 (x**1), not nan from 0 * log(-1)
    d = parse_expression("-(x**(x/x))").derivative()
    assert float(d(np.array(-1.0))) == pytest.approx(-1.0)
    assert float(d.derivative()(np.array(-1.0))) == pytest.approx(0.0)


def test_power_of_a_negative_constant_base():
    # found by hypothesis: ((0 - 1)**(x/x))' is 0 (the value is -1 throughout), not nan from log(-1);
    # where c**b is not real its derivative is not either
    d = parse_expression("-(-((0 - 1)**(x/x)))").derivative()
    assert np.array_equal(d(np.array([1.0, 0.3, -1.7])), [0.0, 0.0, 0.0])
    assert np.isnan(parse_expression("(-2)**x").derivative()(np.array([0.5])))[0]
    assert float(parse_expression("2**x").derivative()(np.array(1.0))) == pytest.approx(2 * np.log(2))
