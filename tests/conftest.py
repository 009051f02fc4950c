"""Shared fixtures; plain helpers are in helpers.py. Figures are drawn off-screen (Agg) in every test."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")  # before matplotlib is first imported by a test module

import pytest  # noqa: E402

from helpers import PROBLEMS, ROVER  # noqa: E402


@pytest.fixture(scope="session")
def problems_dir():
    """The shipped specs' folder (problems/)."""
    return PROBLEMS


@pytest.fixture(scope="session")
def k10():
    """The K10 mini rover preset."""
    return ROVER
