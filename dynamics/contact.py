"""Contact geometry of a rigid grousered wheel in deformable soil.

Angles are measured at the axle from the downward vertical, positive toward
the front of the wheel (Wong & Reece 1967; seed paper Fig. 3a). ``theta_1`` is
the entry angle, ``theta_2 <= 0`` the exit angle and ``theta_m`` the angle of
peak normal stress. Lengths in metres, angles in radians.

Everything here is a CasADi expression of the (possibly symbolic) sinkage,
slip ratio and slip angle, written once against :class:`dynamics.branching.Ops`.
Python branches are taken only on *parameters* (floats of the frozen
:class:`~dynamics.params.Soil` / :class:`~dynamics.params.Wheel`), never on the
state.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .branching import Ops
from .kinematics import spin_ratio
from .params import Soil, Wheel

#: Blend width of the slip-ratio clip in theta_m and in slip-sinkage [-].
SLIP_WIDTH = 0.02

#: Blend width of |sin beta| in the sideways exit angle [-].
SLIP_ANGLE_WIDTH = 0.02

#: Largest sinkage, as a fraction of the wheel diameter, that slip-sinkage may reach.
MAX_SINKAGE_FRACTION = 0.999

#: Smallest theta_m - theta_2 [rad] (guards the equivalent-angle map when c1 = 0).
MIN_REAR_SPAN = 1e-6

#: h_s [m], the grouser height from which a grouser reaches through the shear band at the rim
#: (:func:`grouser_engagement`): a shear band in sand is about ten grain diameters thick
#: (Roscoe, Geotechnique 20(2), 1970), at most 3 mm for fine sands (grains up to 0.3 mm).
GROUSER_ENGAGEMENT_HEIGHT = 3e-3


@dataclass(frozen=True)
class Contact:
    """The state-dependent contact quantities shared by both wheel models.

    Attributes
    ----------
    sinkage : expr
        z0 [m], depth of the rim's lowest point below the undisturbed surface.
    theta_1, theta_2, theta_m : expr
        Entry, exit and peak-stress angles [rad].
    spin_ratio : expr
        rho = r omega / v [-] (:func:`dynamics.kinematics.spin_ratio`).
    slip_angle : expr
        beta [rad].
    shear_radius : float
        R = r + h_g [m], where the grouser tips shear the soil.
    exponent : float or expr
        Sinkage exponent n at this slip (:func:`sinkage_exponent`) [-].
    crossing_length : float
        l [m], the width a soil element crosses sideways under the rim (the
        wheel's width b) with ``soil.side_crossing``; 0 (no crossing-time limit)
        otherwise (:func:`dynamics.stress.shear_displacement`).
    abs_sin_slip_angle : expr
        |sin beta| [-] (:func:`abs_sin`, smooth in the smooth variant).
    thrust_fraction : float or expr
        chi e(h_g) [-], the grousers' thrust fraction along the heading on this
        wheel (:func:`grouser_thrust_fraction`; 0: no grouser thrust).
    """

    sinkage: object
    theta_1: object
    theta_2: object
    theta_m: object
    spin_ratio: object
    slip_angle: object
    shear_radius: float
    exponent: object
    crossing_length: float = 0.0
    abs_sin_slip_angle: object = 0.0
    thrust_fraction: object = 0.0


def shear_radius(wheel: Wheel) -> float:
    """R = r + h_g [m]: grouser tips shear the soil (docs/references.md, "With grousers")."""
    return wheel.radius + wheel.grouser_height


def grouser_engagement(wheel: Wheel) -> float:
    """e(h_g) = 1 - (1 - min(h_g / h_s, 1))^3 [-]: how far the grousers lock the soil between them.

    The grouser thrust (:func:`grouser_thrust_fraction`) needs the soil between
    the grousers held along the heading, so that the rim moves it and the soil
    shears at the tips. A grouser at least h_s = :data:`GROUSER_ENGAGEMENT_HEIGHT`
    tall reaches through the shear band that forms at the rim (e = 1: every
    shipped grouser, 5 mm); a shorter one lies inside the band, which shears
    around it, and a smooth rim (h_g = 0) holds nothing (e = 0). Between, e grows
    from 0 with the slope 3 / h_s and meets 1 with zero first and second
    derivatives: continuous at h_g = 0 and C2 in h_g, the same in both variants
    (h_g is a parameter). docs/wheel.md, "Terms that need grousers".
    """
    t = min(wheel.grouser_height / GROUSER_ENGAGEMENT_HEIGHT, 1.0)
    return 1.0 - (1.0 - t) ** 3


def grouser_thrust_fraction(soil: Soil, wheel: Wheel):
    """chi e(h_g) [-]: the soil's grouser thrust fraction as this wheel's grousers carry it.

    ``soil.grouser_thrust_fraction`` chi is the fraction a fully engaged grouser
    carries (:func:`dynamics.stress.resultant_fractions`); e is
    :func:`grouser_engagement`. chi itself where e = 1 and the float 0 where
    e = 0 (a smooth rim, whatever chi: also while chi is a casadi symbol), so
    neither end changes an expression.
    """
    e = grouser_engagement(wheel)
    chi = soil.grouser_thrust_fraction
    if e == 1.0:
        return chi
    if e == 0.0:
        return 0.0
    return chi * e


def _acos_one_minus(scale: float, sinkage, radius: float):
    """acos(1 - scale z0 / r) = 2 asin(sqrt(scale / 2) sqrt(z0 / r)) [rad].

    Exact where 1 - scale z0 / r rounds to 1, and with sqrt(scale) taken on the
    float the derivative stays finite for every z0 > 0 however small scale is.
    """
    return 2 * ca.asin(((0.5 * scale) ** 0.5) * ca.sqrt(sinkage / radius))


def entry_angle(wheel: Wheel, sinkage):
    """theta_1 = acos(1 - z0 / r) [rad] (Wong & Reece 1967)."""
    return _acos_one_minus(1.0, sinkage, wheel.radius)


def abs_sin(slip_angle, ops: Ops | None):
    """|sin beta| [-]; x^2 / sqrt(x^2 + w^2) in the smooth variant (w = SLIP_ANGLE_WIDTH / sharpness).

    The smooth form is exactly 0 with zero slope at beta = 0 (so nothing
    built on it changes a wheel at beta = 0), with relative error w^2 / (2 x^2):
    within 1 % from beta = 10 deg at sharpness 1.
    """
    sb = ca.sin(slip_angle)
    if ops is not None and ops.is_smooth:
        w = SLIP_ANGLE_WIDTH / ops.sharpness
        return sb * sb / ca.sqrt(sb * sb + w * w)
    return ca.fabs(sb)


def exit_angle(soil: Soil, wheel: Wheel, sinkage, slip_angle=0.0, ops: Ops | None = None):
    """theta_2 = -acos(1 - lambda z0 / r) [rad], lambda = soil.rebound_ratio.

    lambda = 0 gives theta_2 = 0 exactly (and no acos(1), whose derivative is
    infinite): a branch on a parameter, not on the state.

    With ``soil.sideways_contact`` the rear of the rim meets fresh soil as the
    travel turns sideways: lambda' = lambda + (1 - lambda) sin^2(beta), so the
    contact is symmetric (theta_2 = -theta_1) at beta = 90 deg. Written as
    theta_2 = -2 asin(sqrt(lambda' / 2) sqrt(z0 / r)); for lambda = 0,
    sqrt(lambda') = |sin beta| (x^2 / sqrt(x^2 + w^2) in the smooth variant: exactly 0
    at beta = 0, within 1 % from beta = 10 deg at sharpness 1).
    """
    lam = soil.rebound_ratio
    fixed = isinstance(lam, (int, float))
    if soil.sideways_contact:
        sb = ca.sin(slip_angle)
        if fixed and lam == 0:
            root = abs_sin(slip_angle, ops)
        else:
            root = ca.sqrt(lam + (1 - lam) * sb * sb)
        return -2 * ca.asin(ca.fmin(root * ca.sqrt(sinkage / (2 * wheel.radius)), 1.0))
    if fixed and lam == 0:
        return 0.0 * sinkage
    return -_acos_one_minus(lam, sinkage, wheel.radius)


def peak_angle(soil: Soil, theta_1, slip_ratio, ops: Ops):
    """theta_m = (c1 + c2 s) theta_1 [rad] (Wong & Reece 1967; Ishigami 2007).

    The slip ratio is clipped to [0, 1) so that braking keeps the peak at
    c1 theta_1: the fitted relation was measured for driving, and c2 s < 0
    would move the peak behind the axle for a locked wheel.
    """
    s = ops.max(slip_ratio, 0.0, SLIP_WIDTH)
    return (soil.c1 + soil.c2 * s) * theta_1


def dynamic_sinkage(soil: Soil, wheel: Wheel, static_sinkage, slip_ratio, ops: Ops):
    """h = h0 + c4 s [m], dissertation eq. (3.29), c4 = soil.slip_sinkage.

    Eq. (3.29) is stated for driving slip; braking keeps the static sinkage
    here (s is floored at 0), so h >= h0 > 0 everywhere. h is capped below
    the wheel's diameter (a wheel already buried to its top cannot sink
    further, and the contact angles are undefined beyond 2 r).
    """
    h = static_sinkage + soil.slip_sinkage * ops.relu(slip_ratio, SLIP_WIDTH)
    return ops.min(h, MAX_SINKAGE_FRACTION * wheel.diameter, 1e-4)


def sinkage_exponent(soil: Soil, slip_ratio, slip_angle, ops: Ops):
    """n = n0 + n1 max(s, 0) + n2 max(cos beta - rho, 0) + n3 (1 - cos beta) [-] (docs/wheel.md, "Sinkage exponent").

    Ding, Gao, Deng, Iagnemma, J. Terramechanics 48(1), 2011: the exponent of
    the pressure-sinkage law grows with slip (soil under a slipping wheel is
    excavated and loosened, so it carries less at the same depth), n = n0 + n1 s.
    The seed paper's authors calibrate a separate braking coefficient n2 on
    |s| (the header of data/wheel_testbed_trials.csv). Braking is a slip
    along the heading: its slip velocity there is v cos(beta) - r omega (the
    heading component of the travel, as in Ishigami et al. 2007's slip ratio,
    less the rim speed), here in units of the travel speed v, so the braking
    term is n2 max(cos beta - rho, 0) with rho = r omega / v
    (:func:`dynamics.kinematics.spin_ratio`): -s for braking at beta = 0
    (the authors' n2 |s| exactly), fading as cos(beta) for a locked wheel and 0 at
    90 deg, where a wheel dragged sideways does not brake along its heading
    (the trials: a locked wheel sinks 34, 31, 19 and -5 mm deeper than at s = 0 at
    beta = 0, 30, 60, 90 deg). The slip-angle term n3 (1 - cos beta) is this
    package's extension: a wheel turning at the speed of travel (s = 0) slips
    along its heading by v (1 - cos beta), the heading slip ratio of Ishigami
    et al. (2007) at s = 0; the form is even and C-infinity in beta. A constant
    exponent (all coefficients 0) returns the float n0.
    """
    if not soil.exponent_varies:
        return soil.sinkage_exponent
    heading_braking = ca.cos(slip_angle) - spin_ratio(slip_ratio, ops, floor=0.0)
    return (soil.sinkage_exponent + soil.exponent_driving * ops.relu(slip_ratio, SLIP_WIDTH)
            + soil.exponent_braking * ops.relu(heading_braking, SLIP_WIDTH)
            + soil.exponent_lateral * (1 - ca.cos(slip_angle)))


def contact(soil: Soil, wheel: Wheel, sinkage, slip_ratio, slip_angle, ops: Ops) -> Contact:
    """Contact geometry and kinematics at a given sinkage [m], slip ratio [-], slip angle [rad]."""
    theta_1 = entry_angle(wheel, sinkage)
    theta_2 = exit_angle(soil, wheel, sinkage, slip_angle, ops)
    theta_m = peak_angle(soil, theta_1, slip_ratio, ops)
    return Contact(
        sinkage=sinkage,
        theta_1=theta_1,
        theta_2=theta_2,
        theta_m=theta_m,
        spin_ratio=spin_ratio(slip_ratio, ops),
        slip_angle=slip_angle,
        shear_radius=shear_radius(wheel),
        exponent=sinkage_exponent(soil, slip_ratio, slip_angle, ops),
        crossing_length=wheel.width if soil.side_crossing else 0.0,
        abs_sin_slip_angle=abs_sin(slip_angle, ops),
        thrust_fraction=grouser_thrust_fraction(soil, wheel),
    )
