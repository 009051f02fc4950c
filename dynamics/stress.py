"""Stress distributions under a rigid grousered wheel (one source of truth).

Normal stress: Wong & Reece (1967) with Bekker's pressure-sinkage law; shear
stress: Janosi-Hanamoto with the Mohr-Coulomb limit; lateral shear: Ishigami,
Miwa, Nagatani & Yoshida (J. Field Robotics 24(3), 2007), eqs. for j_y and
tau_y. Angles in radians from the downward vertical, stresses in Pa.

Both wheel models (:mod:`dynamics.wheel_reference`, quadrature, and
:mod:`dynamics.wheel_closed_form`, quadratic fits) integrate exactly these
functions; they differ only in how they integrate.

Conventions (decided for the package, stated once here)
-------------------------------------------------------
* Grousers: the shear acts at the shear radius R = r + h_g (the grouser
  tips), so the shear displacement, the shear force element ``tau R b dtheta``
  and the torque arm use R. The normal stress is the blend of docs/references.md
  ``sigma = mu sigma_R + (1 - mu) sigma_r``, where ``sigma_rho`` is the
  Wong-Reece stress ``k rho^n (cos theta - cos theta_1)^n`` written with the
  radius rho of the surface in contact (grouser tips, a fraction mu =
  wheel.grouser_tip_ratio of the rim, at R; bare rim at r). With one entry
  angle for both this is the factor ``mu (R / r)^n + 1 - mu`` on the rim
  stress; the normal force element is ``sigma r b dtheta``.
* Shear displacement with rho = r omega / v (:func:`dynamics.kinematics.spin_ratio`):
  ``j_x = R [(theta_1 - theta) - cos(beta) (sin theta_1 - sin theta) / rho]``,
  ``j_y = R sin(beta) (theta_1 - theta) / rho``. For beta = 0 this is Wong-Reece
  (driving: 1/rho = 1 - s) and for s_I on the heading Ishigami's
  ``j_y = r (1 - s_I) (theta_1 - theta) tan(beta)``; it stays finite for a
  locked wheel (rho floored) and at beta = 90 deg.
* Shear stress, each direction on its own modulus (Ishigami 2007):
  ``tau_i = (c + sigma tan phi) sign(j_i) (1 - exp(-|j_i| / K_i))``. The
  smooth variant uses ``(j / a) (1 - exp(-a / K))``, a = sqrt(j^2 + w^2)
  (:meth:`Ops.odd`), C-infinity at j = 0 (the exact form is only C1 there)
  and within w / (2 K) relative of the exact form everywhere.
* With ``soil.shear_resultant`` the two directions share one curve on the
  resultant of the scaled displacements (:func:`resultant_fractions`); with
  ``soil.grouser_thrust_fraction`` chi > 0 as well, a fraction chi e cos(beta) of
  the shear along the heading is mobilised on j_x alone (the grousers' thrust;
  e = :func:`dynamics.contact.grouser_engagement`, 1 for grousers of 3 mm or
  more, 0 for a smooth rim).
"""

from __future__ import annotations


import casadi as ca
import numpy as np

from .branching import Ops
from .contact import MIN_REAR_SPAN, Contact
from .params import Soil, Wheel

#: Blend width of the smooth floor in (cos theta - cos theta_1)^n [-].
POWER_FLOOR_WIDTH = 1e-4

#: Floor of the base of x^n when n is an expression (keeps d/dn finite) [-].
EXPONENT_BASE_FLOOR = 1e-200

#: Blend width of sign/abs of the shear displacement, as a fraction of K [-].
SHEAR_WIDTH_FRACTION = 0.01

#: Nodes of the mean over the lateral position under the rim (:func:`heading_mobilisation`) [-].
CROSSING_NODES = 4


def pressure_modulus(soil: Soil, wheel: Wheel) -> float:
    """Bekker's k = k_c / b + k_phi [N/m^(n+2)]."""
    return soil.k_c / wheel.width + soil.k_phi


def lateral_modulus_factor(soil: Soil, slip_angle):
    """exp(-a (1 - cos beta)) [-], a = soil.modulus_lateral: the soil's softening under sideways travel.

    Multiplies the pressure-sinkage modulus k (docs/wheel.md, "Lateral softening
    of the modulus"): the exponent n, and with it the shape of the stress
    distribution, is unchanged; only its scale falls as the travel turns
    sideways, log k linearly in 1 - cos beta (the heading slip of a wheel turning
    at the speed of travel, Ishigami et al. 2007). Even and C-infinity in beta,
    1 at beta = 0. a = 0 (every published preset) returns the float 1, so those
    soils' expressions are unchanged.
    """
    a = soil.modulus_lateral
    if _is_number(a) and a == 0:
        return 1.0
    return ca.exp(-a * (1 - ca.cos(slip_angle)))


def contact_modulus(soil: Soil, wheel: Wheel, exponent=None, slip_angle=0.0):
    """k f_g exp(-a (1 - cos beta)) [N/m^(n+2)]: the modulus of the normal stress at this state.

    Bekker's k (:func:`pressure_modulus`), the grouser blend f_g at the
    exponent n (:func:`grouser_stress_factor`) and the lateral softening
    (:func:`lateral_modulus_factor`); shared by the stress and by Bekker's
    sinkage estimate (:func:`dynamics.sinkage.bekker_sinkage`).
    """
    return (pressure_modulus(soil, wheel) * grouser_stress_factor(soil, wheel, exponent)
            * lateral_modulus_factor(soil, slip_angle))


def grouser_stress_factor(soil: Soil, wheel: Wheel, exponent=None) -> float:
    """mu (R / r)^n + (1 - mu) [-]: the grouser blend of the normal stress (module docstring).

    ``exponent`` is n at the state (:func:`dynamics.contact.sinkage_exponent`); default n0.
    """
    n = soil.sinkage_exponent if exponent is None else exponent
    mu = wheel.grouser_tip_ratio
    ratio = (wheel.radius + wheel.grouser_height) / wheel.radius
    return mu * ratio ** n + (1 - mu)


def _is_number(x) -> bool:
    """True for a plain number (a preset's parameter); False for a casadi symbol (calibration)."""
    return isinstance(x, (int, float))


def bekker_power(x, n: float, ops: Ops):
    """x^n for x >= 0 [-]; a smooth floor keeps pow finite and C2 at x = 0 for non-integer n."""
    if _is_number(n):
        if float(n).is_integer():
            return x ** int(n)  # polynomial: smooth as it is, and x >= 0 in its region
        if ops.is_smooth:
            # floor at w log 2 > 0 rather than 0: (softplus)^n has bounded derivatives of all orders
            return ops.relu(x, POWER_FLOOR_WIDTH) ** n
        return ca.fmax(x, 0) ** n
    # n is an expression (slip-dependent exponent, or a fitted symbol): d(x^n)/dn = x^n log x needs
    # x > 0, and the softplus underflows to 0 far below the floor, so the base is floored at a tiny value
    base = ops.relu(x, POWER_FLOOR_WIDTH) if ops.is_smooth else ca.fmax(x, 0)
    return ca.fmax(base, EXPONENT_BASE_FLOOR) ** n


def equivalent_angle(c: Contact, theta, ops: Ops):
    """Rear-region map theta -> theta_e in [theta_m, theta_1] (Wong & Reece 1967).

    theta_e = theta_1 - (theta - theta_2) (theta_1 - theta_m) / (theta_m - theta_2).
    """
    span = ops.max(c.theta_m - c.theta_2, MIN_REAR_SPAN, MIN_REAR_SPAN)
    return c.theta_1 - (theta - c.theta_2) * (c.theta_1 - c.theta_m) / span


def normal_stress(soil: Soil, wheel: Wheel, c: Contact, theta, ops: Ops, *, rear: bool):
    """sigma(theta) [Pa], Wong-Reece front (``rear=False``) or rear region, grouser blend.

    Front, theta_m <= theta <= theta_1: sigma = f_g k r^n (cos theta - cos theta_1)^n
    (k times the lateral softening exp(-a (1 - cos beta)), :func:`contact_modulus`);
    rear, theta_2 <= theta < theta_m: the same at the equivalent angle theta_e.
    The caller knows the region (the quadrature and the fits are split at
    theta_m), so no branch on theta is needed.
    """
    angle = equivalent_angle(c, theta, ops) if rear else theta
    x = ca.cos(angle) - ca.cos(c.theta_1)
    n = c.exponent
    k = contact_modulus(soil, wheel, n, c.slip_angle)
    return k * wheel.radius ** n * bekker_power(x, n, ops)


def rim_travel(c: Contact, theta, crossing=None):
    """The rim's shear travel along the heading [m] in j_x: R (theta_1 - theta), crossing-time limited.

    Classically (Wong & Reece 1967) the rim has moved R (theta_1 - theta) =
    r omega t past a soil element since the entry angle passed it, t =
    (theta_1 - theta) / omega. At a slip angle an element that still has a
    width eta of rim to cross sideways (``crossing``; default the whole width
    l = b) has been under the rim for at most eta / (v |sin beta|) (it entered
    over the rim's leading side no earlier), so the rim has sheared it at most
    r omega eta / (v |sin beta|) = rho eta / |sin beta| (docs/wheel.md,
    "Crossing-time limit"). The rim travel is the lesser of the two,
    min(a, rho eta / |sin beta|) with a = R (theta_1 - theta), written as the
    smooth 4-norm minimum a rho eta / ((rho eta)^4 + (a |sin beta|)^4)^(1/4)
    (within 2^(-1/4) of the minimum at the crossover, exact away from it, the
    same in both variants): equal to a at beta = 0, to rho eta at 90 deg for a
    slowly turning wheel (0 for a locked one: a wheel dragged sideways without
    spinning does not shear the soil along its heading). With
    ``Contact.crossing_length`` 0 (every published preset) it is the classical
    a, the same expression.
    """
    a = c.shear_radius * (c.theta_1 - theta)
    if c.crossing_length == 0:
        return a
    rl = c.spin_ratio * (c.crossing_length if crossing is None else crossing)
    return a * rl / (rl ** 4 + (a * c.abs_sin_slip_angle) ** 4) ** 0.25


def ground_travel(c: Contact, theta):
    """The soil's travel along the heading past the axle [m]: R cos(beta) (sin theta_1 - sin theta) / rho."""
    return c.shear_radius * ca.cos(c.slip_angle) * (ca.sin(c.theta_1) - ca.sin(theta)) / c.spin_ratio


def shear_displacement(c: Contact, theta):
    """(j_x, j_y) [m] at theta: longitudinal and lateral, convention of the module docstring.

    With the crossing-time limit j_x is that of an element with the whole width
    to cross (the trailing side); :func:`heading_mobilisation` averages across it.
    """
    R = c.shear_radius
    if c.crossing_length == 0:
        ground = ca.cos(c.slip_angle) * (ca.sin(c.theta_1) - ca.sin(theta)) / c.spin_ratio
        jx = R * ((c.theta_1 - theta) - ground)  # classical; the same floating-point expression as ever
    else:
        jx = rim_travel(c, theta) - ground_travel(c, theta)
    jy = R * ca.sin(c.slip_angle) * (c.theta_1 - theta) / c.spin_ratio
    return jx, jy


def mobilised_fraction(j, modulus: float, ops: Ops):
    """sign(j) (1 - exp(-|j| / K)) [-] (Janosi-Hanamoto), smooth at j = 0 in the smooth variant."""
    return ops.odd(lambda a: 1 - ca.exp(-a / modulus), j, SHEAR_WIDTH_FRACTION * modulus)


#: Gauss-Legendre nodes and weights on [0, 1] of the mean across the rim's width.
_ETA_NODES, _ETA_WEIGHTS = np.polynomial.legendre.leggauss(CROSSING_NODES)
_ETA_NODES, _ETA_WEIGHTS = 0.5 * (_ETA_NODES + 1.0), 0.5 * _ETA_WEIGHTS


def heading_mobilisation(c: Contact, theta, modulus: float, ops: Ops):
    """Mean across the rim's width of the mobilised fraction along the heading [-].

    At a slip angle the soil crosses the rim sideways: an element a width eta
    from the rim's leading side has been under the rim for at most
    eta / (v |sin beta|), so its rim travel is :func:`rim_travel` with the
    crossing eta (the trailing side eta = b, the leading side 0). The elements
    across the width, eta uniform in [0, b], carry the mean of their
    Janosi-Hanamoto fractions of j_x = rim travel - ground travel
    (Gauss-Legendre in eta, ``CROSSING_NODES`` nodes: within 0.03 of the fine
    mean, the worst near 20 deg where the crossover is sharp;
    tests/test_wheel_sideways.py). At beta = 0 every element has the
    classical j_x.
    """
    total = 0.0
    for w, jx in across_width(c, theta):
        total = total + w * mobilised_fraction(jx, modulus, ops)
    return total


def across_width(c: Contact, theta) -> list[tuple[float, object]]:
    """(weight, j_x) [-, m] of the Gauss-Legendre elements across the rim's width (:func:`heading_mobilisation`).

    j_x = :func:`rim_travel` with the element's crossing eta - :func:`ground_travel`;
    the weights sum to 1 (the mean over eta uniform in [0, b]).
    """
    ground = ground_travel(c, theta)
    return [(float(w), rim_travel(c, theta, float(eta) * c.crossing_length) - ground)
            for eta, w in zip(_ETA_NODES, _ETA_WEIGHTS)]


def resultant_mobilisation(ux, uy, ops: Ops):
    """(f_x, f_y) [-]: one Janosi-Hanamoto curve on the resultant u = |(u_x, u_y)| of scaled displacements.

    f_i = u_i (1 - exp(-u)) / u, u_i = j_i / K_i: the mobilised fraction of the
    Mohr-Coulomb limit is 1 - exp(-u) and the stress points along (u_x, u_y).
    For u_y = 0 this is Janosi-Hanamoto on j_x alone (and vice versa), with the
    same slope 1 / K_i at small displacement; unlike independent curves per
    direction, |(f_x, f_y)| <= 1. Smooth variant: u = sqrt(u_x^2 + u_y^2 + w^2),
    w = SHEAR_WIDTH_FRACTION / sharpness (the blend of :meth:`Ops.odd`).
    """
    if ops.is_smooth:
        w = SHEAR_WIDTH_FRACTION / ops.sharpness
        u = ca.sqrt(ux * ux + uy * uy + w * w)
        g = -ca.expm1(-u) / u
    else:
        u = ca.sqrt(ux * ux + uy * uy)
        g = ca.if_else(u > 0, -ca.expm1(-u) / ca.fmax(u, 1e-300), 1.0)
    return ux * g, uy * g


def resultant_fractions(soil: Soil, c: Contact, theta, jx, jy, ops: Ops):
    """(f_x, f_y) [-] with ``soil.shear_resultant`` (docs/wheel.md, "Shear on the resultant displacement").

    Each element across the width (the crossing-time limit, :func:`heading_mobilisation`)
    has its own j_x and the common j_y; the fractions are their mean across the width.
    With ``soil.grouser_thrust_fraction`` chi each element's heading fraction is
    g f(j_x) + (1 - g) f_x(resultant), g = chi e cos(beta) (:func:`shear_stresses`;
    chi e = ``Contact.thrust_fraction``, 0 on a smooth rim), in the same pass over
    the elements.
    """
    kx, ky = soil.shear_modulus_x, soil.shear_modulus_y
    chi = c.thrust_fraction  # chi e(h_g): nothing on a smooth rim
    thrust = not (_is_number(chi) and chi == 0)  # a casadi symbol while it is fitted
    if c.crossing_length == 0 and not thrust:
        return resultant_mobilisation(jx / kx, jy / ky, ops)
    g = chi * ca.cos(c.slip_angle) if thrust else 0.0  # the travel's component across the grousers
    elements = [(1.0, jx)] if c.crossing_length == 0 else across_width(c, theta)
    fx = fy = 0.0
    for w, jx_eta in elements:
        ax, ay = resultant_mobilisation(jx_eta / kx, jy / ky, ops)
        if thrust:
            ax = (1 - g) * ax + g * mobilised_fraction(jx_eta, kx, ops)
        fx, fy = fx + w * ax, fy + w * ay
    return fx, fy


def shear_stresses(soil: Soil, c: Contact, theta, sigma, ops: Ops):
    """(tau_x, tau_y) [Pa] at theta for the normal stress sigma there (Mohr-Coulomb limit).

    Fractions of the limit c + sigma tan(phi): each direction on its own curve
    (Ishigami 2007), or with ``shear_resultant`` on the resultant curve
    (:func:`resultant_fractions`). With ``grouser_thrust_fraction`` chi as
    well, the heading fraction is g f_x(j_x) + (1 - g) f_x(resultant), g = chi e
    cos(beta) (docs/wheel.md, "Grouser thrust along the heading"; e the grousers'
    engagement, :func:`dynamics.contact.grouser_engagement`): the grousers,
    plates across the rim, push the soil along the heading by passive
    resistance, mobilised by the heading displacement whatever the soil does
    sideways, in proportion to the travel's component across them (cos beta);
    along them (sin beta) the soil slides in the grooves and only the friction
    on the resultant acts. |f_x|, |f_y| <= 1; |f| <= sqrt(2 / (2 - g)).
    """
    jx, jy = shear_displacement(c, theta)
    limit = soil.cohesion + sigma * ca.tan(soil.friction_angle)
    if soil.shear_resultant:
        fx, fy = resultant_fractions(soil, c, theta, jx, jy, ops)
        return limit * fx, limit * fy
    if c.crossing_length == 0:
        fx = mobilised_fraction(jx, soil.shear_modulus_x, ops)
    else:
        fx = heading_mobilisation(c, theta, soil.shear_modulus_x, ops)
    return limit * fx, limit * mobilised_fraction(jy, soil.shear_modulus_y, ops)
