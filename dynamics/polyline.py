"""Piecewise-linear cross-sections written in CasADi, differentiable in their vertices.

A trench cross-section is a polyline with a fixed number of vertices ``K``
(coincident vertices stand for absent features), ``y`` non-decreasing and
``z = 0`` at both ends; outside it the surface is undisturbed (``z = 0``).
Units: metres.
"""

from __future__ import annotations

import casadi as ca

from .branching import EXACT, Ops

#: Segments shorter than this [m] count as absent (their slope is taken as 0):
#: it regularises the slope dz/dy of coincident vertices without a branch.
SEGMENT_EPS = 1e-9

#: Blend width [m] of the hinge corners in the smooth variant.
HINGE_WIDTH = 1e-4


def segment_slopes(y_vertices, z_vertices):
    """Slopes dz/dy [-] of the K - 1 segments, 0 for coincident vertices.

    dz dy / (dy^2 + eps^2) equals dz / dy to a relative 1e-8 for segments
    longer than 10 micrometres and is smooth in the vertex positions.
    """
    dy = y_vertices[1:] - y_vertices[:-1]
    dz = z_vertices[1:] - z_vertices[:-1]
    return dz * dy / (dy * dy + SEGMENT_EPS**2)


def profile_on_grid(y_vertices, z_vertices, y, *, ops: Ops = EXACT):
    """Height z [m] of the polyline at the lateral positions ``y`` [m] (column vector).

    Written as a sum of hinges, z(y) = sum_k (slope_k - slope_{k-1}) relu(y - y_k),
    so it is linear interpolation between vertices and 0 outside them; the
    smooth variant rounds each corner over ``HINGE_WIDTH / sharpness``.
    """
    yv = ca.vec(y_vertices)
    zv = ca.vec(z_vertices)
    yg = ca.vec(y)
    k = yv.numel()
    slopes = segment_slopes(yv, zv)
    zero = ca.DM.zeros(1, 1)
    kinks = ca.vertcat(slopes, zero) - ca.vertcat(zero, slopes)  # K slope changes
    # grid x vertices matrix of hinge arguments
    arg = ca.repmat(yg, 1, k) - ca.repmat(yv.T, yg.numel(), 1)
    hinge = ops.relu(arg, HINGE_WIDTH)
    return ca.mtimes(hinge, kinks)


def polyline_area(y_vertices, z_vertices):
    """Signed area [m^2] between the polyline and z = 0 (trapezoid rule, exact for a polyline)."""
    yv = ca.vec(y_vertices)
    zv = ca.vec(z_vertices)
    dy = yv[1:] - yv[:-1]
    return ca.sum1(0.5 * (zv[1:] + zv[:-1]) * dy)


__all__ = ["SEGMENT_EPS", "HINGE_WIDTH", "segment_slopes", "profile_on_grid", "polyline_area"]
