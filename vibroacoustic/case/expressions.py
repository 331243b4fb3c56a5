r"""Field expressions of a case file: ``"0.01 * cos(theta)"``, evaluated safely.

A load that varies over a surface or a volume is given as a string, an arithmetic
expression of the point's coordinates,

* ``x``, ``y``, ``z``: Cartesian coordinates, m;
* ``r``, ``theta``, ``phi``: spherical coordinates about the load's ``centre`` (default
  the origin): ``r = |x - c|``, ``theta`` the polar angle from ``+z`` (0 .. pi),
  ``phi`` the azimuth from ``+x`` towards ``+y`` (-pi .. pi);
* ``pi`` and ``e``;

numbers (``1j`` is the imaginary unit, so ``"1j * 0.01 * cos(theta)"`` is a complex
amplitude), the operators ``+ - * / **`` and unary ``-``/``+``, the comparisons
``< <= > >= == !=`` (1 where true, 0 elsewhere; not of complex values), parentheses, and
the functions of :data:`FUNCTIONS` (NumPy's ``sin``, ``cos``, ..., ``where``).

The text is never given to ``eval`` or ``exec``: :func:`parse_expression` parses it with
:mod:`ast` and refuses every node outside that list (attributes, subscripts, other
names and calls, keywords, lambdas, comprehensions, strings, ...) with a
:class:`~vibroacoustic.case.CaseError` naming the key, the text and the offending part;
:meth:`Expression.evaluate` walks the checked tree with NumPy, vectorised over arrays of
points (the quadrature points of a surface or volume), and refuses a value that is not
finite at some point (``1 / x`` at ``x = 0``, ``sqrt(-1)``, ``log(0)``), naming the key
and the point.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .schema import CaseError

__all__ = ["Expression", "parse_expression", "NAMES", "CONSTANTS", "FUNCTIONS", "MAX_LENGTH"]

#: The coordinates an expression may use.
NAMES: tuple[str, ...] = ("x", "y", "z", "r", "theta", "phi")
#: The named constants.
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e}
#: The functions an expression may call: name -> (NumPy function, number of arguments).
FUNCTIONS: dict[str, tuple[Callable[..., Any], int]] = {
    "sin": (np.sin, 1), "cos": (np.cos, 1), "tan": (np.tan, 1),
    "arcsin": (np.arcsin, 1), "arccos": (np.arccos, 1), "arctan": (np.arctan, 1),
    "arctan2": (np.arctan2, 2),
    "sinh": (np.sinh, 1), "cosh": (np.cosh, 1), "tanh": (np.tanh, 1),
    "exp": (np.exp, 1), "log": (np.log, 1), "log10": (np.log10, 1), "sqrt": (np.sqrt, 1),
    "abs": (np.abs, 1),
    "minimum": (np.minimum, 2), "maximum": (np.maximum, 2), "where": (np.where, 3),
}
#: The longest expression accepted, characters.
MAX_LENGTH = 500

_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.true_divide,
    ast.Pow: np.power}
_UNARY: dict[type, Callable[[Any], Any]] = {ast.USub: np.negative, ast.UAdd: np.positive}
_COMPARE: dict[type, Callable[[Any, Any], Any]] = {
    ast.Lt: np.less, ast.LtE: np.less_equal, ast.Gt: np.greater, ast.GtE: np.greater_equal,
    ast.Eq: np.equal, ast.NotEq: np.not_equal}

#: What each refused node is, in words.
_WHAT: dict[type, str] = {
    ast.Attribute: "attribute access", ast.Subscript: "a subscript", ast.Lambda: "a lambda",
    ast.ListComp: "a comprehension", ast.SetComp: "a comprehension",
    ast.DictComp: "a comprehension", ast.GeneratorExp: "a comprehension",
    ast.IfExp: "a conditional expression (use where(condition, a, b))",
    ast.BoolOp: "'and' / 'or' (use where, minimum or maximum)",
    ast.List: "a list", ast.Tuple: "a tuple", ast.Dict: "a dict", ast.Set: "a set",
    ast.JoinedStr: "a string", ast.NamedExpr: "an assignment", ast.Starred: "unpacking",
    ast.Await: "await", ast.Yield: "yield", ast.YieldFrom: "yield", ast.Slice: "a slice",
}


def _allowed_summary() -> str:
    return (f"allowed: numbers (1j is the imaginary unit), the names {list(NAMES)} and "
            f"{list(CONSTANTS)}, + - * / ** and comparisons, and the functions "
            f"{list(FUNCTIONS)}")


@dataclass(frozen=True)
class Expression:
    """A checked field expression (build with :func:`parse_expression`).

    Attributes
    ----------
    text : str
        The expression as written.
    key : str
        Its key path in the case file (``loads.sphere.normal_velocity_ms``), for messages.
    centre : tuple of 3 floats
        The centre of ``r``, ``theta``, ``phi``, m.
    names : frozenset of str
        The coordinates it uses (a subset of :data:`NAMES`).
    """

    text: str
    key: str
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    names: frozenset[str] = frozenset()
    _tree: ast.expr | None = field(default=None, repr=False, compare=False)

    def __str__(self) -> str:
        return self.text

    @property
    def uses_centre(self) -> bool:
        """Whether it uses ``r``, ``theta`` or ``phi`` (so depends on :attr:`centre`)."""
        return bool(self.names & {"r", "theta", "phi"})

    def coordinates(self, points: np.ndarray) -> dict[str, np.ndarray]:
        """The values of the names of :data:`NAMES` at ``points`` (shape ``(3, ...)``)."""
        x = np.asarray(points, dtype=float)
        if x.shape[:1] != (3,):
            raise ValueError(f"points of shape {x.shape} are not allowed: must be (3, ...)")
        d = x - np.asarray(self.centre, dtype=float).reshape((3,) + (1,) * (x.ndim - 1))
        rho = np.hypot(d[0], d[1])
        return {"x": x[0], "y": x[1], "z": x[2], "r": np.sqrt(rho ** 2 + d[2] ** 2),
                "theta": np.arctan2(rho, d[2]), "phi": np.arctan2(d[1], d[0])}

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Alias of :meth:`evaluate`."""
        return self.evaluate(points)

    def evaluate(self, points: np.ndarray) -> np.ndarray:
        """The expression at ``points`` (shape ``(3, ...)``), an array of shape
        ``points.shape[1:]``: real, or complex where the expression is.

        Raises
        ------
        CaseError
            If the value is not finite at some point (naming the key and the first such
            point), or a comparison meets a complex value.
        """
        tree = self._tree if self._tree is not None else _check(self.text, self.key)[0]
        values = self.coordinates(points)
        shape = np.asarray(points).shape[1:]
        with np.errstate(all="ignore"):
            out = np.asarray(self._walk(tree, values))
        out = np.broadcast_to(out, shape).copy()
        if not np.iscomplexobj(out):
            out = out.astype(float)
        bad = ~np.isfinite(out)
        if bad.any():
            where = np.asarray(points, dtype=float).reshape(3, -1)[:, int(np.flatnonzero(
                bad.ravel())[0])]
            first = out.ravel()[bad.ravel()][0]
            raise CaseError(
                f"{self.key}={self.text!r} is not allowed: it is not finite ({first}) at "
                f"{int(bad.sum())} of the {bad.size} points where it is evaluated, e.g. at "
                f"x = [{where[0]:.6g}, {where[1]:.6g}, {where[2]:.6g}] m (a division by "
                "zero, or sqrt / log of a negative or zero number?)")
        return out

    def _walk(self, node: ast.expr, values: dict[str, np.ndarray]) -> Any:
        """The value of a checked node."""
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.Name):
            return values[node.id] if node.id in values else CONSTANTS[node.id]
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](self._walk(node.operand, values))
        if isinstance(node, ast.BinOp):
            return _BINARY[type(node.op)](self._walk(node.left, values),
                                          self._walk(node.right, values))
        if isinstance(node, ast.Compare):
            left = self._walk(node.left, values)
            result: Any = True
            for op, comparator in zip(node.ops, node.comparators):
                right = self._walk(comparator, values)
                for side in (left, right):
                    if np.iscomplexobj(side) and np.any(np.imag(side) != 0):
                        raise CaseError(f"{self.key}={self.text!r} is not allowed: the "
                                        f"comparison {_segment(self.text, node)!r} meets a "
                                        "complex value")
                result = np.logical_and(result, _COMPARE[type(op)](np.real(left),
                                                                   np.real(right)))
                left = right
            return np.asarray(result, dtype=float)
        assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)  # _check
        function = FUNCTIONS[node.func.id][0]
        args = [self._walk(a, values) for a in node.args]
        if node.func.id == "where":
            args[0] = np.asarray(args[0]) != 0
        return function(*args)


def _segment(text: str, node: ast.AST) -> str:
    """The source of ``node`` in ``text``."""
    return ast.get_source_segment(text, node) or ast.unparse(node)


def _check(text: str, key: str) -> tuple[ast.expr, frozenset[str]]:
    """The parsed and checked tree of ``text``, and the coordinate names it uses."""
    if len(text) > MAX_LENGTH:
        raise CaseError(f"{key}: an expression of {len(text)} characters is not allowed: at "
                        f"most {MAX_LENGTH}")
    if not text.strip():
        raise CaseError(f"{key}={text!r} is not allowed: an empty expression")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as err:
        detail = getattr(err, "msg", str(err))
        raise CaseError(f"{key}={text!r} is not allowed: not a valid expression ({detail}); "
                        f"{_allowed_summary()}") from None
    source = text.strip()
    used: set[str] = set()

    def refuse(node: ast.AST, what: str, hint: str = "") -> CaseError:
        return CaseError(f"{key}={text!r} is not allowed: {what} {_segment(source, node)!r}"
                         f"{hint}; {_allowed_summary()}")

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.Constant):
            value = node.value
            if isinstance(value, bool) or not isinstance(value, (int, float, complex)):
                raise refuse(node, "the constant")
            # Numbers become floats before anything is computed (no unbounded integers).
            node.value = complex(value) if isinstance(value, complex) else float(value)
            return
        if isinstance(node, ast.Name):
            if node.id in NAMES:
                used.add(node.id)
                return
            if node.id in CONSTANTS:
                return
            hint = (" (write 1j for the imaginary unit)" if node.id in ("i", "j", "I", "J")
                    else " (a function needs its arguments: name(...))"
                    if node.id in FUNCTIONS else "")
            raise refuse(node, "the unknown name", hint)
        if isinstance(node, ast.UnaryOp):
            if type(node.op) not in _UNARY:
                raise refuse(node, "the operator")
            visit(node.operand)
            return
        if isinstance(node, ast.BinOp):
            if type(node.op) not in _BINARY:
                raise refuse(node, "the operator")
            visit(node.left)
            visit(node.right)
            return
        if isinstance(node, ast.Compare):
            if any(type(op) not in _COMPARE for op in node.ops):
                raise refuse(node, "the comparison")
            visit(node.left)
            for comparator in node.comparators:
                visit(comparator)
            return
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name):
                raise refuse(node.func, "the call of")
            name = node.func.id
            if name not in FUNCTIONS:
                raise refuse(node.func, "the call of the unknown function")
            if node.keywords:
                raise refuse(node, "keyword arguments in")
            if any(isinstance(a, ast.Starred) for a in node.args):
                raise refuse(node, "unpacking in")
            arity = FUNCTIONS[name][1]
            if len(node.args) != arity:
                raise refuse(node, "the call", f" ({name} takes {arity} argument"
                                   f"{'s' * (arity > 1)}, not {len(node.args)})")
            for a in node.args:
                visit(a)
            return
        raise refuse(node, _WHAT.get(type(node), f"{type(node).__name__}"))

    visit(tree.body)
    return tree.body, frozenset(used)


def parse_expression(text: str, key: str,
                     centre: Sequence[float] = (0.0, 0.0, 0.0)) -> Expression:
    """Check ``text`` and return it as an :class:`Expression`.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"0.01 * cos(theta)"``.
    key : str
        Its key path in the case file; every message starts with it.
    centre : 3 floats, optional
        Centre of ``r``, ``theta``, ``phi``, m (default the origin).

    Raises
    ------
    CaseError
        For text that is not a valid expression, longer than :data:`MAX_LENGTH`, or has
        a part outside the whitelist (the message names that part).
    """
    if not isinstance(text, str):
        raise CaseError(f"{key}={text!r} is not allowed: an expression is a string")
    tree, names = _check(text, key)
    c = tuple(float(v) for v in centre)
    if len(c) != 3:
        raise ValueError(f"centre={centre!r} is not allowed: must be 3 numbers")
    return Expression(text, key, (c[0], c[1], c[2]), names, tree)
