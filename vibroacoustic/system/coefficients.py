"""Coefficients ``f(omega)`` of affine operators and loads, as data.

A coefficient is a name, a *kind* from :data:`COEFFICIENT_KINDS` and the kind's numeric
parameters, e.g. ``Coefficient("-omega^2 alpha^2/omega^^2", kind="pml_mass",
parameters=(-1j, 15000.0, 2))``. Its value is computed by the kind's one function, so two
coefficients with the same name, kind and parameters are equal (they compare, hash and
fingerprint by value: :mod:`vibroacoustic.fingerprints`), pickle without code, and are
recognised by a checkpoint in another process. Every coefficient the package builds is of
a registered kind. ``Coefficient(name, function)`` still wraps an arbitrary callable for
user code (kind ``"callable"``); such a coefficient is equal only to itself.

A kind's function is package code, identified by the kind's name: a change of what a kind
computes takes a new name (or a new fingerprint version), else checkpoints of the old one
would be reused.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ..materials import fractional_zener_factor

__all__ = ["CALLABLE", "COEFFICIENT_KINDS", "CoefficientKind", "Coefficient", "ONE",
           "MINUS_OMEGA_SQUARED", "I_OMEGA"]

Number = int | float | complex


@dataclass(frozen=True)
class CoefficientKind:
    """A family of coefficients ``f(omega; parameters)``: the function and its parameters' names.

    ``evaluate(omega, *parameters)`` must accept real and complex ``omega`` (the reduced
    sweep samples coefficients on circles in the complex plane). ``choices`` lists the
    allowed values of integer parameters (e.g. a power).
    """

    name: str
    parameters: tuple[str, ...]
    formula: str
    evaluate: Callable[..., Any] = field(repr=False)
    choices: Mapping[str, tuple[int, ...]] = field(default_factory=dict, repr=False)


# The expressions below are written in the arithmetic order of the lambdas they replaced,
# so that the values are bit for bit those of earlier versions. ``h = omega + alpha
# omega_s`` is the PML's stretch frequency (``PMLProfile.stretch_frequency``).

def _pml_mass(omega: Any, alpha: complex, shift: float, power: int) -> Any:
    if power == 1:
        return -omega * omega * alpha / (omega + alpha * shift)
    return -omega * omega * alpha ** power / (omega + alpha * shift) ** power


def _pml_radial(omega: Any, alpha: complex, shift: float, sigma: float, term: int) -> Any:
    h = omega + alpha * shift
    if term == 0:
        return h / (h + alpha * sigma)
    if term == 1:
        return 2 * alpha / (h + alpha * sigma)
    return alpha * alpha / (h * (h + alpha * sigma))


def _pml_bgt_mass(omega: Any, alpha: complex, shift: float, tau: float, sound_speed: float,
                  radius: float) -> Any:
    stretch = 1.0 + alpha * tau / (omega + alpha * shift)
    return 1j * omega / sound_speed * stretch ** 2 + stretch / radius


def _pml_bgt_curvature(omega: Any, alpha: complex, shift: float, tau: float,
                       sound_speed: float, radius: float) -> Any:
    stretch = 1.0 + alpha * tau / (omega + alpha * shift)
    return radius * stretch / (2.0 * (1.0 + 1j * omega / sound_speed * radius * stretch))


def _pml_bgt_curvature_slope(omega: Any, alpha: complex, shift: float, tau: float,
                             sound_speed: float, radius: float) -> Any:
    stretch = 1.0 + alpha * tau / (omega + alpha * shift)
    return 1.0 / (2.0 * (1.0 + 1j * omega / sound_speed * radius * stretch) ** 2)


def _fractional_zener(omega: Any, b: float, tau: float, alpha: float) -> Any:
    return fractional_zener_factor(omega, b, tau, alpha)


def _fractional_zener_inverse(omega: Any, b: float, tau: float, alpha: float) -> Any:
    return 1.0 / fractional_zener_factor(omega, b, tau, alpha)


def _registry(*kinds: CoefficientKind) -> Mapping[str, CoefficientKind]:
    return MappingProxyType({k.name: k for k in kinds})


_PML = ("alpha", "frequency_shift")
#: ``(b, tau, alpha)``, named as the fields of :class:`~vibroacoustic.materials.FractionalZener`.
_FRACTIONAL_ZENER = ("high_frequency_ratio", "relaxation_time_s", "order")

#: The coefficient kinds, by name (read-only). ``alpha = -i`` for ``exp(+i omega t)``
#: (:attr:`~vibroacoustic.physics.acoustics.PMLProfile.alpha`), ``omega^ = omega + alpha
#: omega_s`` the PML's stretch frequency, ``s~_o = 1 + alpha tau_o / omega^`` the radial
#: stretch at its outer sphere (see :mod:`vibroacoustic.system.acoustic`). The
#: ``fractional_zener`` kinds are the normalised complex modulus ``g`` of a
#: :class:`~vibroacoustic.materials.FractionalZener` solid and its inverse (the pressure
#: block of the mixed form, ``-M_p / lambda*``); principal branch, analytic off
#: ``omega in i [0, inf)``, no zeros or poles on the principal sheet for ``0 < alpha < 1``.
COEFFICIENT_KINDS: Mapping[str, CoefficientKind] = _registry(
    CoefficientKind("constant", ("value",), "c", lambda omega, value: value),
    CoefficientKind("minus_omega_squared", (), "-omega^2", lambda omega: -omega * omega),
    CoefficientKind("i_omega", (), "i omega", lambda omega: 1j * omega),
    CoefficientKind("pml_tangential", _PML, "alpha / omega^",
                    lambda omega, alpha, shift: alpha / (omega + alpha * shift)),
    CoefficientKind("pml_mass", (*_PML, "power"), "-omega^2 alpha^n / omega^^n", _pml_mass,
                    {"power": (1, 2, 3)}),
    CoefficientKind("pml_i_omega", (*_PML, "power"), "i omega (alpha / omega^)^n",
                    lambda omega, alpha, shift, power:
                    1j * omega * (alpha / (omega + alpha * shift)) ** power,
                    {"power": (1, 2)}),
    CoefficientKind("pml_radial", (*_PML, "sigma", "term"),
                    "[omega^, 2 alpha, alpha^2 / omega^][term] / (omega^ + alpha sigma)",
                    _pml_radial, {"term": (0, 1, 2)}),
    CoefficientKind("bgt_curvature", ("radius", "sound_speed"), "R / (2 (1 + i omega R / c))",
                    lambda omega, radius, c: radius / (2.0 * (1.0 + 1j * omega * radius / c))),
    CoefficientKind("pml_bgt_mass", (*_PML, "tau", "sound_speed", "radius"),
                    "i omega / c s~_o^2 + s~_o / R_o", _pml_bgt_mass),
    CoefficientKind("pml_bgt_curvature", (*_PML, "tau", "sound_speed", "radius"),
                    "R_o s~_o / (2 (1 + i omega / c R_o s~_o))", _pml_bgt_curvature),
    CoefficientKind("pml_bgt_curvature_slope", (*_PML, "tau", "sound_speed", "radius"),
                    "1 / (2 (1 + i omega / c R_o s~_o)^2)", _pml_bgt_curvature_slope),
    CoefficientKind("fractional_zener", _FRACTIONAL_ZENER,
                    "(1 + b (i omega tau)^alpha) / (1 + (i omega tau)^alpha)", _fractional_zener),
    CoefficientKind("fractional_zener_inverse", _FRACTIONAL_ZENER,
                    "(1 + (i omega tau)^alpha) / (1 + b (i omega tau)^alpha)",
                    _fractional_zener_inverse),
)

#: The kind of a coefficient that wraps a user's callable.
CALLABLE = "callable"


def _parameter(kind: CoefficientKind, name: str, value: object) -> Number:
    """``value`` as a Python ``float`` or ``complex`` (NumPy scalars and integers
    included; the arithmetic of the kinds is the same for both), or ``int`` for a
    parameter with ``choices``."""
    allowed = kind.choices.get(name)
    if allowed is not None:
        if not isinstance(value, bool | np.bool_) and value in allowed:
            return int(value)
        raise ValueError(f"{name}={value!r} is not allowed for a {kind.name!r} coefficient: "
                         f"must be one of {list(allowed)}")
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Complex):
        raise ValueError(f"{name}={value!r} is not allowed for a {kind.name!r} coefficient: "
                         "must be a number")
    if isinstance(value, numbers.Real):
        return float(value)
    return complex(value)


@dataclass(frozen=True, init=False)
class Coefficient:
    """A named scalar function ``f(omega)`` of the angular frequency (rad/s).

    Parameters
    ----------
    name : str
        What the coefficient is (a label in reports and fingerprints).
    function : callable, optional
        ``f(omega)`` for a user-defined coefficient (kind ``"callable"``). Give either
        ``function`` or ``kind``.
    kind : str, optional
        One of :data:`COEFFICIENT_KINDS`.
    parameters : sequence of numbers, optional
        The kind's parameters, in the order of its ``parameters`` names; stored as a
        tuple of Python ``int``/``float``/``complex``.

    Notes
    -----
    Coefficients of a registered kind compare, hash and fingerprint by ``(name, kind,
    parameters)``; a callable one by its function's identity. Calling one gives
    ``complex(f(omega))`` for real or complex ``omega``.
    """

    name: str
    kind: str
    parameters: tuple[Number, ...]
    _function: Callable[[Any], Any] | None = field(repr=False)

    def __init__(self, name: str, function: Callable[[Any], Any] | None = None, *,
                 kind: str | None = None, parameters: Sequence[Number] = ()) -> None:
        if (function is None) == (kind is None):
            raise ValueError(f"Coefficient {name!r}: give either a function or a kind (one "
                             f"of {sorted(COEFFICIENT_KINDS)}), not "
                             f"{'both' if function is not None else 'neither'}")
        values: tuple[Number, ...]
        if function is not None:
            if not callable(function):
                raise ValueError(f"function={function!r} is not allowed: must be callable")
            if len(parameters):
                raise ValueError(f"Coefficient {name!r}: parameters={parameters!r} are only "
                                 "for a coefficient of a registered kind")
            kind, values = CALLABLE, ()
        else:
            spec = COEFFICIENT_KINDS.get(str(kind))
            if spec is None:
                raise ValueError(f"kind={kind!r} is not allowed: must be one of "
                                 f"{sorted(COEFFICIENT_KINDS)} (or give a function)")
            given = tuple(parameters)
            if len(given) != len(spec.parameters):
                raise ValueError(f"parameters={given!r} is not allowed for a {spec.name!r} "
                                 f"coefficient: must be {len(spec.parameters)} numbers "
                                 f"{spec.parameters}")
            values = tuple(_parameter(spec, n, v) for n, v in zip(spec.parameters, given))
        object.__setattr__(self, "name", str(name))
        object.__setattr__(self, "kind", str(kind))
        object.__setattr__(self, "parameters", values)
        object.__setattr__(self, "_function", function)

    @classmethod
    def constant(cls, value: Number, name: str | None = None) -> Coefficient:
        """``f = value`` (named by its repr unless ``name`` is given)."""
        return cls(repr(value) if name is None else name, kind="constant", parameters=(value,))

    @property
    def is_data(self) -> bool:
        """Whether this coefficient is of a registered kind (not a wrapped callable)."""
        return self._function is None

    @property
    def function(self) -> Callable[[Any], Any]:
        """``f(omega)`` as a callable (the wrapped one, or this coefficient)."""
        return self.__call__ if self._function is None else self._function

    def __call__(self, omega: Any) -> complex:
        if self._function is not None:
            return complex(self._function(omega))
        return complex(COEFFICIENT_KINDS[self.kind].evaluate(omega, *self.parameters))


#: ``f = 1``: stiffness-like terms.
ONE = Coefficient("1", kind="constant", parameters=(1.0,))
#: ``f = -omega^2``: mass-like terms.
MINUS_OMEGA_SQUARED = Coefficient("-omega^2", kind="minus_omega_squared")
#: ``f = i omega``: damping-like terms (``exp(+i omega t)``).
I_OMEGA = Coefficient("i omega", kind="i_omega")
