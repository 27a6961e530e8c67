"""Which claims a strategy accepts: the claim families of the chain."""

from __future__ import annotations

from ..certified import RegionSign
from ..claims import PSD, Claim, Identity, Sign, ZeroSet


def region(claim: Claim) -> bool:
    """A region sign claim (:class:`~shapeverify.engine.certified.RegionSign`)."""
    return isinstance(claim, RegionSign)


def region_exact_first(claim: Claim) -> bool:
    """A region sign claim that asks for the exact strategies before the certified search."""
    return isinstance(claim, RegionSign) and claim.exact_first


def scalar(claim: Claim) -> bool:
    """An identity or a sign claim over a box domain (not a region claim)."""
    return isinstance(claim, Identity | Sign) and not region(claim)


def identity(claim: Claim) -> bool:
    return isinstance(claim, Identity)


def plain_sign(claim: Claim) -> bool:
    return isinstance(claim, Sign) and not region(claim)


def psd(claim: Claim) -> bool:
    return isinstance(claim, PSD)


def zeroset(claim: Claim) -> bool:
    return isinstance(claim, ZeroSet)


def searchable(claim: Claim) -> bool:
    """Claims the sampled counterexample search handles (identity, sign, PSD)."""
    return isinstance(claim, Identity | Sign | PSD) and not region(claim)
