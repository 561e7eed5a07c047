"""Policies on the full 3D robot against the path-following targets: ``python -m
studies.follower3d`` (see :mod:`studies.follower3d.targets`)."""

from .targets import main

__all__ = ["main"]
