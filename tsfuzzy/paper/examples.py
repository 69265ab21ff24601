"""The models of the paper's numerical examples.

* :func:`stabilization_example` -- section 3.1.1, the two-rule model of Lazarini et al.
  (2021) with parameters ``a`` and ``b``.
* :func:`doa_example` -- section 3.2.1, Example 7 of Lee, Park and Joo (2012), with its
  membership functions, their gradients, the state box and the gradient vertices.
* :func:`doa_memberships` and :func:`doa_gradients` -- the same membership functions and
  gradients for many states at once, as :func:`tsfuzzy.ensemble.simulate_batch` takes
  them (``membership=``, ``gradient=``).
* :func:`inverted_pendulum` -- the inverted pendulum on a cart of Tanaka and Wang
  (2001, chapter 2): the plant, their two-rule approximation and an exact four-rule
  sector model (:mod:`tsfuzzy.plants`, :mod:`tsfuzzy.sector`).
* :func:`double_well` -- a Duffing-like double well with its exact four-rule sector
  model on ``|x| <= 1.5``.
* :func:`ball_and_beam` -- a ball and beam (4 states, 2 premises) with its exact
  four-rule sector model.

* :func:`random_spd` -- random symmetric positive definite matrices, for the chapters'
  numerical checks of the proofs (chapters 2 and 3).
* :func:`random_model` -- the seeded random TS models of the study of chapter 9 (beyond
  the paper: how often the derivative term of the control law helps).

The three plants are written once, as equations (:mod:`tsfuzzy.equations`): their
numeric functions, the premises' gradients (``sympy.diff``), the identity of the model
with the plant (proven by SymPy simplification) and the bounds of the premises and of
``zeta`` (proven by interval arithmetic with branch and bound) all come from those
equations.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validation import integer, positive_scalar, real_array

#: The range of the two spreads of :func:`random_model` (log-uniform between them).
SPREAD_RANGE: tuple[float, float] = (0.1, 3.0)
import sympy as sp

from ..equations import PlantEquations, plant_equations
from ..models import TSModel
from ..plants import Plant
from ..sector import SectorModel, sector_model

__all__ = [
    "BALL_B",
    "BALL_G",
    "PLANT_SCALES",
    "PLANT_TERMS",
    "LocalExample",
    "PlantExample",
    "ball_and_beam",
    "ball_and_beam_equations",
    "doa_example",
    "doa_gradients",
    "doa_memberships",
    "double_well",
    "inverted_pendulum",
    "pendulum_equations",
    "random_model",
    "random_plant",
    "random_spd",
    "random_spreads",
    "stabilization_example",
]


def stabilization_example(a: float, b: float) -> TSModel:
    """The model of the paper's section 3.1.1.

    ``A_1 = [[3.6, -1.6], [6.2, -4.3]]``, ``A_2 = [[-a, -1.6], [6.2, -4.3]]``,
    ``B_1 = [-0.45, -3]'``, ``B_2 = [-b, -3]'``. The paper studies ``a in [0, 10]`` and
    ``b in [1, 2]``. No membership functions are given (the global conditions need only
    bounds on their derivatives).

    Parameters
    ----------
    a, b : float
        The parameters of the second rule: ``A_2[0, 0] = -a`` and ``B_2[0, 0] = -b``.

    Returns
    -------
    TSModel
        ``r = 2``, ``n = 2``, ``m = 1``.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.stabilization_example(a=2.0, b=1.5)
    >>> model
    TSModel(r=2, n=2, m=1, membership=no, gradient=no)
    >>> model.A[1]
    array([[-2. , -1.6],
           [ 6.2, -4.3]])
    >>> model.B[1].ravel()
    array([-1.5, -3. ])
    """
    a = float(real_array("a", a, ndim=0))
    b = float(real_array("b", b, ndim=0))
    A = [[[3.6, -1.6], [6.2, -4.3]], [[-a, -1.6], [6.2, -4.3]]]
    B = [[[-0.45], [-3.0]], [[-b], [-3.0]]]
    return TSModel(A, B)


@dataclass(frozen=True)
class LocalExample:
    """A TS model with what the local conditions (Theorem 3) need.

    Attributes
    ----------
    model : TSModel
        With membership functions and gradients.
    xbar : (n,) ndarray
        The state box ``|x_k| <= xbar_k``.
    zeta : list of (s_v, n) ndarray
        ``zeta[v]`` holds the row vectors whose convex hull contains ``grad h_v(x)`` for
        every ``x`` in the box.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> isinstance(ex, examples.LocalExample)
    True
    >>> small = examples.LocalExample(model=ex.model, xbar=np.array([1.0, 1.0]),
    ...                                   zeta=ex.zeta)
    >>> small.xbar, len(small.zeta)
    (array([1., 1.]), 2)
    """

    model: TSModel
    xbar: np.ndarray
    zeta: list


def _h(x: np.ndarray) -> np.ndarray:
    s = np.sin(x[0])
    return np.array([(1 + s) / 2, (1 - s) / 2])


def _grad_h(x: np.ndarray) -> np.ndarray:
    c = 0.5 * np.cos(x[0])
    return np.array([[c, 0.0], [-c, 0.0]])


def doa_example() -> LocalExample:
    """The model of the paper's section 3.2.1 (Lee, Park and Joo, 2012, Example 7).

    ``A_1 = [[4, -4], [-1, -2]]``, ``A_2 = [[-2, -4], [20, -2]]``, ``B_1 = [1, 10]'``,
    ``B_2 = [1, 1]'``; ``h_1 = (1 + sin x_1)/2``, ``h_2 = (1 - sin x_1)/2``; the box
    ``|x_1| <= 2``, ``|x_2| <= 1.35 pi``; and, as in the paper, the gradient vertices
    ``zeta^1 = {[0.5, 0], [-0.5, 0]}``, ``zeta^2 = {[-0.5, 0], [0.5, 0]}``.

    Returns
    -------
    LocalExample

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> ex.model
    TSModel(r=2, n=2, m=1, membership=yes, gradient=yes)
    >>> np.round(ex.xbar, 3)
    array([2.   , 4.241])
    >>> np.round(ex.model.memberships([np.pi / 6, 0.0]), 3)
    array([0.75, 0.25])
    >>> [z.shape for z in ex.zeta]
    [(2, 2), (2, 2)]
    """
    A = [[[4.0, -4.0], [-1.0, -2.0]], [[-2.0, -4.0], [20.0, -2.0]]]
    B = [[[1.0], [10.0]], [[1.0], [1.0]]]
    model = TSModel(A, B, membership=_h, gradient=_grad_h)
    xbar = np.array([2.0, 1.35 * np.pi])
    zeta = [np.array([[0.5, 0.0], [-0.5, 0.0]]), np.array([[-0.5, 0.0], [0.5, 0.0]])]
    return LocalExample(model=model, xbar=xbar, zeta=zeta)


def _states(X: ArrayLike) -> np.ndarray:
    X = real_array("X", X)
    if X.ndim != 2 or X.shape[1] != 2:
        raise ValueError(f"X must have shape (N, 2), one state per row, got shape {X.shape}")
    return X


def doa_memberships(X: ArrayLike) -> np.ndarray:
    """The membership grades of :func:`doa_example` at many states at once.

    ``h_1 = (1 + sin x_1)/2`` and ``h_2 = (1 - sin x_1)/2`` at every row of ``X``: the
    vectorised form of ``doa_example().model.memberships``, for the ``membership=``
    argument of :func:`tsfuzzy.ensemble.simulate_batch` and :func:`tsfuzzy.ensemble.basin`.

    Parameters
    ----------
    X : (N, 2) array_like
        States, one per row.

    Returns
    -------
    (N, 2) ndarray
        ``H[k, i] = h_i(X[k])`` (N states, r = 2 rules).

    Raises
    ------
    ValueError
        If ``X`` does not have shape (N, 2) or has non-finite entries.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> H = examples.doa_memberships([[np.pi / 6, 0.0], [0.0, 1.0]])
    >>> np.round(H, 3)
    array([[0.75, 0.25],
           [0.5 , 0.5 ]])
    """
    s = np.sin(_states(X)[:, 0])
    return np.column_stack([(1 + s) / 2, (1 - s) / 2])


def doa_gradients(X: ArrayLike) -> np.ndarray:
    """The gradients of the membership grades of :func:`doa_example` at many states.

    ``grad h_1 = [cos(x_1)/2, 0]`` and ``grad h_2 = -grad h_1`` at every row of ``X``: the
    vectorised form of ``doa_example().model.gradients``, for the ``gradient=`` argument
    of :func:`tsfuzzy.ensemble.simulate_batch` and :func:`tsfuzzy.ensemble.basin`.

    Parameters
    ----------
    X : (N, 2) array_like
        States, one per row.

    Returns
    -------
    (N, 2, 2) ndarray
        ``G[k, i] = grad h_i(X[k])`` (N states, r = 2 rules, n = 2 states).

    Raises
    ------
    ValueError
        If ``X`` does not have shape (N, 2) or has non-finite entries.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.doa_example()
    >>> G = examples.doa_gradients([[np.pi / 3, 0.0]])
    >>> G.shape, np.round(G[0], 3)
    ((1, 2, 2), array([[ 0.25,  0.  ],
           [-0.25,  0.  ]]))
    >>> bool(np.allclose(G[0], ex.model.gradients([np.pi / 3, 0.0])))
    True

    Many states at once, as the batch integrator takes them:

    >>> gains = tsf.simulation.Gains(K=np.array([[[11.003, -8.742]], [[12.179, -12.03]]]),
    ...                              L=np.array([[[-0.13, 0.134]], [[0.13, -0.134]]]))
    >>> res = tsf.ensemble.simulate_batch(
    ...     ex.model, gains, [[0.5, 0.5], [-0.5, 1.0]], t_final=8.0, dt=0.01, box=ex.xbar,
    ...     membership=examples.doa_memberships, gradient=examples.doa_gradients)
    >>> res.status
    array([1, 1])
    """
    X = _states(X)
    c, z = 0.5 * np.cos(X[:, 0]), np.zeros(len(X))
    return np.stack([np.column_stack([c, z]), np.column_stack([-c, z])], axis=1)


# -- plants of the textbook -------------------------------------------------------------

@dataclass(frozen=True)
class PlantExample:
    """A plant with its TS models, from :func:`inverted_pendulum`, :func:`double_well` or
    :func:`ball_and_beam`.

    Attributes
    ----------
    plant : Plant
        The nonlinear plant itself.
    sector : SectorModel
        Its exact sector-nonlinearity model on a box (``sector.model`` the TS model).
    approximation : TSModel or None
        An approximate TS model (the textbook's two rules for the pendulum), or None.
    initial_states : (k, n) ndarray
        Initial states the textbook simulates from (for the pendulum: 60, 80 and 85
        degrees at rest).
    parameters : dict of str to float
        The plant's constants.
    equations : PlantEquations or None
        The equations the plant and its sector model were derived from
        (:mod:`tsfuzzy.equations`), or None (callables).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.inverted_pendulum()
    >>> ex.plant, ex.approximation.r, ex.sector.model.r
    (Plant('inverted pendulum', n=2, m=1, input-affine: yes, vectorized: yes), 2, 4)
    >>> ex.sector.provenance[0][:7], ex.sector.identity[:7]
    ('proven:', 'proven:')
    """

    plant: Plant
    sector: SectorModel
    approximation: TSModel | None
    initial_states: np.ndarray
    parameters: dict
    equations: PlantEquations | None = None


#: The constants of Tanaka and Wang's pendulum: g (m/s^2), pendulum mass m and cart
#: mass M (kg), half-length l (m); a = 1 / (m + M).
PENDULUM = {"g": 9.8, "m": 2.0, "M": 8.0, "l": 0.5, "a": 1.0 / 10.0}


def _exact(value: float) -> sp.Rational:
    """The decimal a constant is written as, exactly (``9.8`` is ``49/5``)."""
    return sp.Rational(repr(float(value)))


def pendulum_equations() -> PlantEquations:
    """The pendulum's equations and its sector split, in SymPy (the constants ``PENDULUM``).

    ``x1dot = x2``, ``x2dot = (g sin x1 - a m l x2^2 sin(2 x1) / 2 - a cos(x1) u) /
    (4l/3 - a m l cos^2 x1)``, written ``x2dot = z1 x1 + z2 u`` with
    ``z1 = sinc(x1) (g - a m l x2^2 cos x1) / (4l/3 - a m l cos^2 x1)`` and
    ``z2 = -a cos x1 / (4l/3 - a m l cos^2 x1)``. The constants enter as the decimals
    they are written as (``g = 49/5``).

    Returns
    -------
    PlantEquations
        With ``identity`` proven by SymPy, which simplifies the difference between
        the field and ``A(z) x + B(z) u`` to 0 row by row.

    Examples
    --------
    >>> from tsfuzzy.paper import examples
    >>> eqs = examples.pendulum_equations()
    >>> eqs.premise_symbols, eqs.identity[:7]
    ((z1, z2), 'proven:')
    """
    c = PENDULUM
    g, a, m, l = (_exact(c[k]) for k in ("g", "a", "m", "l"))
    x1, x2, u, z1, z2 = sp.symbols("x1 x2 u z1 z2")
    den = 4 * l / 3 - a * m * l * sp.cos(x1) ** 2
    field = [x2, (g * sp.sin(x1) - a * m * l * x2 ** 2 * sp.sin(2 * x1) / 2
                  - a * sp.cos(x1) * u) / den]
    premises = {z1: sp.sinc(x1) * (g - a * m * l * x2 ** 2 * sp.cos(x1)) / den,
                z2: -a * sp.cos(x1) / den}
    return plant_equations([x1, x2], [u], premises, A=[[0, 1], [z1, 0]], B=[[0], [z2]],
                           field=field, name="inverted pendulum")


def inverted_pendulum(angle: float = np.radians(88.0), velocity: float = 4.0) -> PlantExample:
    """The inverted pendulum on a cart of Tanaka and Wang (2001, chapter 2).

    ``x1`` is the angle from the vertical, ``x2`` the angular velocity, ``u`` the force
    on the cart: ``x1dot = x2``, ``x2dot = (g sin x1 - a m l x2^2 sin(2 x1) / 2 -
    a cos(x1) u) / (4l/3 - a m l cos^2 x1)`` with ``g = 9.8``, ``m = 2``, ``M = 8``,
    ``2l = 1``, ``a = 1 / (m + M)`` (``PENDULUM``).

    * ``approximation``: the textbook's two rules, the plant linearised at ``x1 = 0``
      and at ``x1 = 88`` degrees (``beta = cos 88``): ``A_1 = [[0, 1], [g / (4l/3 -
      a m l), 0]]``, ``B_1 = [0, -a / (4l/3 - a m l)]'``, ``A_2 = [[0, 1], [2g / (pi
      (4l/3 - a m l beta^2)), 0]]``, ``B_2 = [0, -a beta / (4l/3 - a m l beta^2)]'``.
      The textbook draws its memberships without formulas; here ``h_1 = (1 - s(x1 -
      pi/4)) s(x1 + pi/4)`` with the logistic ``s(y) = 1 / (1 + exp(-7 y))`` (about 1
      near 0, about 0 beyond 70 degrees; our choice), ``h_2 = 1 - h_1``. Its region is
      that of the sector model.
    * ``sector``: an exact model on ``|x1| <= angle``, ``|x2| <= velocity``, with the
      premises ``z1 = sin(x1)/x1 (g - a m l x2^2 cos x1) / (4l/3 - a m l cos^2 x1)``
      (``x2dot = z1 x1 + z2 u``) and ``z2 = -a cos x1 / (4l/3 - a m l cos^2 x1)``:
      four rules, from :func:`pendulum_equations`: the identity with the plant proven
      symbolically, the bounds and ``zeta`` proven by interval arithmetic (see its
      ``provenance``). At
      ``|x1| = pi/2`` the input has no effect (``cos x1 = 0``): the region must stay
      inside ``|x1| < pi/2``, where the textbook states its exact model.

    Parameters
    ----------
    angle : float, optional
        Half-width of the sector model's region in ``x1`` (radians), in (0, pi/2);
        88 degrees by default, the angle of the textbook's second rule.
    velocity : float, optional
        Half-width of the region in ``x2`` (rad/s), > 0.

    Returns
    -------
    PlantExample
        ``initial_states`` are the textbook's 60, 80 and 85 degrees at rest.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.inverted_pendulum()
    >>> x, u = np.array([1.2, -0.8]), np.array([3.0])
    >>> bool(np.allclose(ex.sector.model.dynamics(x, u), ex.plant.field(x, u)))
    True
    >>> np.degrees(ex.initial_states[:, 0])
    array([60., 80., 85.])
    """
    angle = positive_scalar("angle", angle)
    if not angle < np.pi / 2:
        raise ValueError(f"angle must lie in (0, pi/2): at |x1| = pi/2 the input has no "
                         f"effect on the pendulum; got {angle}")
    velocity = positive_scalar("velocity", velocity)
    c = PENDULUM
    g, a = c["g"], c["a"]
    region = np.array([[-angle, -velocity], [angle, velocity]])
    equations = pendulum_equations()
    plant = equations.plant()
    sector = equations.sector_model(region)

    aml = c["a"] * c["m"] * c["l"]
    beta = np.cos(np.radians(88.0))
    d1, d2 = 4.0 * c["l"] / 3.0 - aml, 4.0 * c["l"] / 3.0 - aml * beta ** 2
    A_tw = [[[0.0, 1.0], [g / d1, 0.0]], [[0.0, 1.0], [2.0 * g / (np.pi * d2), 0.0]]]
    B_tw = [[[0.0], [-a / d1]], [[0.0], [-a * beta / d2]]]

    def logistic(y: np.ndarray) -> np.ndarray:
        return 1.0 / (1.0 + np.exp(-7.0 * y))

    def h(x: np.ndarray) -> np.ndarray:
        x1 = np.asarray(x, dtype=float)[0]
        h1 = (1.0 - logistic(x1 - np.pi / 4)) * logistic(x1 + np.pi / 4)
        return np.array([h1, 1.0 - h1])

    def grad_h(x: np.ndarray) -> np.ndarray:
        x1 = float(np.asarray(x, dtype=float)[0])
        sp, sm = logistic(x1 - np.pi / 4), logistic(x1 + np.pi / 4)
        d = -7.0 * sp * (1 - sp) * sm + (1.0 - sp) * 7.0 * sm * (1 - sm)
        return np.array([[d, 0.0], [-d, 0.0]])

    approximation = TSModel(A_tw, B_tw, membership=h, gradient=grad_h, region=region)
    x0 = np.array([[np.radians(v), 0.0] for v in (60.0, 80.0, 85.0)])
    return PlantExample(plant=plant, sector=sector, approximation=approximation,
                        initial_states=x0, parameters=dict(PENDULUM, angle=angle,
                                                           velocity=velocity),
                        equations=equations)


def double_well(half_width: float = 1.5, damping: float = 1.0,
                cubic_damping: float = 1.0) -> PlantExample:
    """A Duffing-like double well and its exact four-rule sector model.

    ``x1dot = x2``, ``x2dot = x1 - x1^3 - damping x2 - cubic_damping x2^3 + u``:
    the premises ``z1 = x1^2`` and ``z2 = x2^2`` give ``A(z) = [[0, 1], [1 - z1,
    -damping - cubic_damping z2]]``, ``B = [0, 1]'``, exact on
    ``|x_k| <= half_width``, where both premises lie in ``[0, half_width^2]`` (the
    bounds are found and proven by interval arithmetic, from the equations).

    Parameters
    ----------
    half_width : float, optional
        The region ``|x1|, |x2| <= half_width`` (> 0).
    damping, cubic_damping : float, optional
        The linear and cubic damping coefficients.

    Returns
    -------
    PlantExample
        With ``approximation`` None; ``initial_states`` the corners at 0.9 of the
        region.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.double_well()
    >>> ex.sector.bounds
    array([[0.  , 2.25],
           [0.  , 2.25]])
    >>> x, u = np.array([1.4, -0.3]), np.array([0.2])
    >>> bool(np.allclose(ex.sector.model.dynamics(x, u), ex.plant.field(x, u)))
    True
    """
    w = positive_scalar("half_width", half_width)
    c1 = float(real_array("damping", damping))
    c3 = float(real_array("cubic_damping", cubic_damping))

    x1, x2, u, z1, z2 = sp.symbols("x1 x2 u z1 z2")
    k1, k3 = _exact(c1), _exact(c3)
    equations = plant_equations(
        [x1, x2], [u], {z1: x1 ** 2, z2: x2 ** 2},
        A=[[0, 1], [1 - z1, -k1 - k3 * z2]], B=[[0], [1]],
        field=[x2, x1 - x1 ** 3 - k1 * x2 - k3 * x2 ** 3 + u], name="double well")
    plant = equations.plant()
    sector = equations.sector_model(np.array([[-w, -w], [w, w]]))
    x0 = 0.9 * w * np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
    return PlantExample(plant=plant, sector=sector, approximation=None, initial_states=x0,
                        parameters={"half_width": w, "damping": c1, "cubic_damping": c3},
                        equations=equations)


#: The ball and beam's constants: gravity, and ``1 / (1 + J / (m R^2))`` for a solid
#: ball (``J = 2/5 m R^2``).
BALL_G, BALL_B = 9.81, 1.0 / 1.4


def ball_and_beam_equations() -> PlantEquations:
    """The ball and beam's equations and its sector split, in SymPy.

    ``x = (r, rdot, theta, thetadot)``, ``rddot = b (r thetadot^2 - g sin theta)``,
    ``thetaddot = u``, with ``z1 = sinc(theta)`` and ``z2 = thetadot^2``
    (``g = 981/100``, ``b = 5/7``).

    Returns
    -------
    PlantEquations
        With ``identity`` proven by SymPy, which simplifies the difference between
        the field and ``A(z) x + B(z) u`` to 0 row by row.

    Examples
    --------
    >>> from tsfuzzy.paper import examples
    >>> eqs = examples.ball_and_beam_equations()
    >>> eqs.n, eqs.p, eqs.identity[:7]
    (4, 2, 'proven:')
    """
    r, rd, th, thd, u, z1, z2 = sp.symbols("r rdot theta thetadot u z1 z2")
    gs, bs = _exact(BALL_G), sp.Rational(5, 7)
    return plant_equations(
        [r, rd, th, thd], [u], {z1: sp.sinc(th), z2: thd ** 2},
        A=[[0, 1, 0, 0], [bs * z2, 0, -bs * gs * z1, 0], [0, 0, 0, 1], [0, 0, 0, 0]],
        B=[[0], [0], [0], [1]], field=[rd, bs * (r * thd ** 2 - gs * sp.sin(th)), thd, u],
        name="ball and beam")


def ball_and_beam(half_widths: ArrayLike = (1.0, 1.0, 0.5, 1.0)) -> PlantExample:
    """A ball and beam (4 states, 2 premises) and its four-rule sector model.

    ``x = (r, rdot, theta, thetadot)``, ``rddot = b (r thetadot^2 - g sin theta)`` with
    ``b = 1 / (1 + J / (m R^2)) = 1 / 1.4`` (a solid ball), ``thetaddot = u``. The
    premises ``z1 = sin(theta) / theta`` (``sympy.sinc``, defined at 0) and
    ``z2 = thetadot^2`` give ``A(z)`` with ``b z2`` and ``-b g z1`` in its second row,
    ``B = e4``; the plant itself on the box ``|x_k| <= half_widths_k`` where the premises
    keep to their bounds, which are proven by interval arithmetic from the equations
    (``sector.provenance``), as the identity of the model with the plant is
    (``sector.identity``).

    Parameters
    ----------
    half_widths : (4,) array_like, optional
        The region (> 0).

    Returns
    -------
    PlantExample
        With ``approximation`` None; ``initial_states`` the eight corners of half the
        region with ``r > 0``.

    Examples
    --------
    >>> import numpy as np
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.ball_and_beam()
    >>> ex.sector.model.r, ex.plant
    (4, Plant('ball and beam', n=4, m=1, input-affine: yes, vectorized: yes))
    >>> x, u = np.array([0.3, -0.2, 0.4, 0.5]), np.array([0.7])
    >>> bool(np.allclose(ex.sector.model.dynamics(x, u), ex.plant.field(x, u)))
    True
    """
    xbar = real_array("half_widths", half_widths)
    if xbar.shape != (4,) or not np.all(xbar > 0):
        raise ValueError(f"half_widths must be 4 numbers > 0, got {half_widths!r}")
    g, b = BALL_G, BALL_B
    equations = ball_and_beam_equations()
    plant = equations.plant()
    sector = equations.sector_model(xbar)
    signs = np.array([[1.0, *rest] for rest in itertools.product((1.0, -1.0), repeat=3)])
    return PlantExample(plant=plant, sector=sector, approximation=None,
                        initial_states=0.5 * signs * xbar,
                        parameters={"g": g, "b": b, "half_widths": xbar.copy()},
                        equations=equations)


def random_spd(rng: np.random.Generator, n: int, shift: float | None = None) -> np.ndarray:
    """A random symmetric positive definite matrix ``G G' + shift I``.

    ``G`` has standard normal entries drawn from ``rng`` (one ``rng.normal(size=(n, n))``
    call, so a seeded generator gives reproducible matrices).

    Parameters
    ----------
    rng : numpy.random.Generator
        The source of the entries of ``G``.
    n : int
        The size.
    shift : float, optional
        The multiple of the identity added (> 0); ``n`` by default.

    Returns
    -------
    (n, n) ndarray

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> S = examples.random_spd(np.random.default_rng(0), 3, shift=0.5)
    >>> S.shape, bool(np.allclose(S, S.T)), bool(np.linalg.eigvalsh(S).min() >= 0.5)
    ((3, 3), True, True)
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    n = integer("n", n, minimum=1)
    shift = float(n) if shift is None else positive_scalar("shift", shift)
    G = rng.normal(size=(n, n))
    return G @ G.T + shift * np.eye(n)


def random_model(seed: int, r: int, n: int, m: int, *, spread_a: float | None = None,
                 spread_b: float | None = None) -> TSModel:
    """A seeded random TS model: ``r`` local pairs scattered around a common random pair.

    ``A_i = A0 + spread_a E_i / sqrt(n)`` and ``B_i = B0 + spread_b F_i / sqrt(m)``, where
    ``A0 sqrt(n)``, ``B0 sqrt(m)``, ``E_i`` and ``F_i`` have independent standard normal
    entries: the common pair has a state matrix of spectral radius about 1 (one time
    unit) and an input matrix whose columns have a root-mean-square norm of
    ``sqrt(n / m)`` (each holds ``n`` entries of variance ``1 / m``: 1.41 at ``n = 2``,
    ``m = 1``; 0.71 at ``n = 2``, ``m = 4``), not one, and the spreads set how far the
    rules are from it. Unless given, the spreads are drawn log-uniform in
    ``SPREAD_RANGE``, each model its own: with small spreads the rules are so alike that
    one quadratic Lyapunov function serves all of them, with large ones they are so
    different that no condition certifies the model, and in between the conditions can
    differ. The mixture makes the study informative at every
    size (the share of models the quadratic PDC conditions certify, by size, is in the
    study's record); fixing the spreads gives one slice of it.

    The numbers come from ``numpy.random.default_rng([seed, r, n, m])``, so that
    ``(seed, r, n, m)`` rebuilds a model, and models of different sizes with the same
    seed are unrelated. The draws are, in order: the two spreads (always drawn, so the
    matrices do not depend on whether spreads are given), ``A0``, ``B0``, then ``E_i``
    and ``F_i`` rule by rule.

    What this does not represent: TS models of real plants, whose rules share most
    entries (only the nonlinear terms change from rule to rule, as in the paper's
    examples), whose entries have physical scales, and whose rules come from sector
    nonlinearities over a few premise variables. Unstructured normal perturbations are
    a neutral stand-in, not a sample of such models.

    Parameters
    ----------
    seed : int
        A non-negative integer.
    r, n, m : int
        Rules (>= 2), states and inputs (>= 1).
    spread_a, spread_b : float, optional
        The spreads (> 0); drawn from the seed when not given.

    Returns
    -------
    TSModel
        ``A`` of shape ``(r, n, n)``, ``B`` of shape ``(r, n, m)``; no membership
        functions (the global conditions need only bounds on their derivatives).

    Raises
    ------
    ValueError
        If a size or the seed is not an integer in range, or a spread is not positive.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> model = examples.random_model(7, r=3, n=2, m=1)
    >>> model
    TSModel(r=3, n=2, m=1, membership=no, gradient=no)
    >>> again = examples.random_model(7, 3, 2, 1)
    >>> bool(np.array_equal(model.A, again.A) and np.array_equal(model.B, again.B))
    True
    >>> examples.random_model(7, 3, 2, 1, spread_a=0.0)
    Traceback (most recent call last):
        ...
    ValueError: spread_a must be a finite number > 0, got 0.0
    """
    rng = np.random.default_rng(_key(seed, r, n, m))
    drawn = _spreads(rng)
    sa = float(drawn[0]) if spread_a is None else positive_scalar("spread_a", spread_a)
    sb = float(drawn[1]) if spread_b is None else positive_scalar("spread_b", spread_b)
    _, r, n, m = _key(seed, r, n, m)
    A0 = rng.normal(size=(n, n)) / np.sqrt(n)
    B0 = rng.normal(size=(n, m)) / np.sqrt(m)
    A, B = [], []
    for _ in range(r):
        A.append(A0 + sa * rng.normal(size=(n, n)) / np.sqrt(n))
        B.append(B0 + sb * rng.normal(size=(n, m)) / np.sqrt(m))
    return TSModel(A, B)


def random_spreads(seed: int, r: int, n: int, m: int) -> tuple[float, float]:
    """The spreads ``(spread_a, spread_b)`` that :func:`random_model` draws for a model.

    Parameters
    ----------
    seed, r, n, m : int
        As in :func:`random_model`.

    Returns
    -------
    (float, float)

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> sa, sb = examples.random_spreads(7, 3, 2, 1)
    >>> bool(examples.SPREAD_RANGE[0] <= min(sa, sb) <= examples.SPREAD_RANGE[1])
    True
    """
    drawn = _spreads(np.random.default_rng(_key(seed, r, n, m)))
    return float(drawn[0]), float(drawn[1])


def _key(seed: int, r: int, n: int, m: int) -> list[int]:
    """The checked seed and sizes of a random model, as its generator's seed."""
    return [integer("seed", seed, minimum=0), integer("r", r, minimum=2),
            integer("n", n, minimum=1), integer("m", m, minimum=1)]


def _spreads(rng: np.random.Generator) -> np.ndarray:
    lo, hi = np.log10(SPREAD_RANGE)
    return 10.0 ** rng.uniform(lo, hi, size=2)


#: The nonlinear terms of :func:`random_plant`: for each, ``f(s)``, ``f'(s)``, the range
#: ``|s| <= c`` of its argument on the region, and its exact bounds there.
PLANT_TERMS: dict[str, tuple] = {
    # a pendulum's g sin(x) / x: a stiffness that falls with the angle
    "sinc": (lambda s: np.sinc(s / np.pi),
             lambda s: np.where(np.abs(s) < 1e-4, -s / 3.0,
                                (s * np.cos(s) - np.sin(s)) / np.where(s == 0, 1.0, s) ** 2),
             2.5, (float(np.sin(2.5) / 2.5), 1.0)),
    # a hardening spring's k x^2 (Duffing)
    "square": (lambda s: s * s, lambda s: 2.0 * s, 1.0, (0.0, 1.0)),
    # a pendulum's cos(x) on the input: a gain that falls with the angle
    "cos": (np.cos, lambda s: -np.sin(s), 1.4, (float(np.cos(1.4)), 1.0)),
    # a saturating stiffness 1 / (1 + x^2)
    "saturation": (lambda s: 1.0 / (1.0 + s * s), lambda s: -2.0 * s / (1.0 + s * s) ** 2,
                   2.0, (0.2, 1.0)),
}

#: The ranges of :func:`random_plant`'s scales, drawn log-uniform: the half-widths of the
#: region (the states' units) and the plant's natural frequency (its time unit).
PLANT_SCALES: dict[str, tuple[float, float]] = {"half_width": (0.1, 10.0),
                                                 "frequency": (0.3, 10.0)}


def random_plant(seed: int, p: int, n: int, m: int) -> PlantExample:
    """A seeded random plant built like a real one, and its exact sector model (``2^p`` rules).

    The plant is ``xdot = A(z(x)) x + B(z(x)) u`` with ``p`` premise variables, each one
    nonlinear term of one state, as in mechanical plants: ``z_j = f_j(c_j x_k / w_k)``
    with ``f_j`` drawn from :data:`PLANT_TERMS` (a pendulum's ``sin(x)/x`` or ``cos x``, a
    hardening spring's ``x^2``, a saturation ``1 / (1 + x^2)``) and ``x_k`` a random
    state. The region is the box ``|x_k| <= w_k``, on which each ``z_j`` lies in its
    exact bounds (given to :func:`tsfuzzy.sector.sector_model`, which checks them on its
    sample), so the TS model is exact on the region. Drawn from the seed and sizes:

    * scales, log-uniform in :data:`PLANT_SCALES`: the half-widths ``w_k`` (the states'
      units) and a natural frequency ``omega`` (the time unit); with
      ``D = diag(w)``, ``A_0 = omega D G D^{-1}`` and ``B_0 = omega D F / sqrt(m)``,
      where ``sqrt(n) G`` and ``F`` have standard normal entries (so that in the
      states' units the linear part has a spectral radius of about ``omega``, and a
      unit input moves a state by about its half-width per time unit);
    * each term ``j`` multiplies one entry: a term of kind ``"cos"`` an entry ``(i, l)``
      of ``B`` (``B(z) = B_0 + z_j b_j e_i e_l'``), the others an entry ``(i, k)`` of
      ``A`` (``A(z) = A_0 + z_j a_j e_i e_k'``), with ``a_j`` of the size
      ``omega w_i / w_k`` (times a standard normal) and ``b_j`` of that of the column
      ``l`` of ``B_0``.

    So the ``2^p`` rules share every entry but ``p`` (at most), the nonlinearities live
    on a bounded region, and the entries carry the scales of the states: unlike
    :func:`random_model`, whose rules are unstructured perturbations of one pair.

    Parameters
    ----------
    seed : int
        A non-negative integer.
    p : int
        Premise variables (>= 1): ``2^p`` rules.
    n, m : int
        States (>= 1) and inputs (>= 1).

    Returns
    -------
    PlantExample
        ``plant`` (the ODE itself, input-affine), ``sector`` (its exact TS model on the
        region, ``sector.model`` with ``r = 2^p``, memberships and their gradients),
        ``approximation`` None, ``initial_states`` the region's corners at 0.9 (at most
        16 of them), and ``parameters``: the drawn scales and, for each term, its kind,
        state and entry.

    Raises
    ------
    ValueError
        If a size or the seed is not an integer in range.

    Examples
    --------
    >>> import numpy as np
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> ex = examples.random_plant(3, p=2, n=3, m=1)
    >>> ex.sector.model
    TSModel(r=4, n=3, m=1, membership=yes, gradient=yes, region=yes)
    >>> x, u = 0.5 * ex.sector.region[1], np.array([0.3])
    >>> bool(np.allclose(ex.sector.model.dynamics(x, u), ex.plant.field(x, u)))
    True
    """
    seed = integer("seed", seed, minimum=0)
    p = integer("p", p, minimum=1)
    n = integer("n", n, minimum=1)
    m = integer("m", m, minimum=1)
    rng = np.random.default_rng([seed, p, n, m, 31])
    (w_lo, w_hi), (o_lo, o_hi) = PLANT_SCALES["half_width"], PLANT_SCALES["frequency"]
    w = 10.0 ** rng.uniform(np.log10(w_lo), np.log10(w_hi), size=n)
    omega = float(10.0 ** rng.uniform(np.log10(o_lo), np.log10(o_hi)))
    A0 = omega * (w[:, None] * rng.normal(size=(n, n)) / np.sqrt(n)) / w[None, :]
    B0 = omega * w[:, None] * rng.normal(size=(n, m)) / np.sqrt(m)
    kinds = list(PLANT_TERMS)
    A = np.zeros((p + 1, n, n))
    B = np.zeros((p + 1, n, m))
    A[0], B[0] = A0, B0
    premises, gradients, bounds, terms = [], [], [], []
    for j in range(p):
        kind = kinds[int(rng.integers(len(kinds)))]
        f, df, c, bnd = PLANT_TERMS[kind]
        k, i = int(rng.integers(n)), int(rng.integers(n))
        scale = c / w[k]
        if kind == "cos":
            col = int(rng.integers(m))
            B[j + 1, i, col] = rng.normal() * np.linalg.norm(B0[:, col])
            entry = ("B", i, col)
        else:
            A[j + 1, i, k] = rng.normal() * omega * w[i] / w[k]
            entry = ("A", i, k)
        premises.append(lambda x, f=f, k=k, scale=scale: f(scale * x[k]))

        def gradient(x, df=df, k=k, scale=scale):
            x = np.asarray(x, dtype=float)
            g = np.zeros_like(x)
            g[k] = scale * df(scale * x[k])
            return g

        gradients.append(gradient)
        bounds.append(bnd)
        terms.append({"kind": kind, "state": k, "entry": entry})

    def drift(x: np.ndarray) -> np.ndarray:
        z = np.array([fn(x) for fn in premises])
        return (A[0] + np.tensordot(z, A[1:], axes=1)) @ x

    def input_matrix(x: np.ndarray) -> np.ndarray:
        z = np.array([fn(x) for fn in premises])
        return B[0] + np.tensordot(z, B[1:], axes=1)

    plant = Plant.affine(drift, input_matrix, n, m,
                         name=f"random plant {seed} (p={p}, n={n}, m={m})")
    sector = sector_model(A, B, premises, gradients, np.vstack([-w, w]), bounds=bounds)
    signs = np.array(list(itertools.product((1.0, -1.0), repeat=n)))[:16]
    return PlantExample(plant=plant, sector=sector, approximation=None,
                        initial_states=0.9 * signs * w,
                        parameters={"half_width": w.tolist(), "frequency": omega,
                                    "terms": terms})
