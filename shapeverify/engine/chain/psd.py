"""Positive semidefiniteness: an exact Σ c_k w_k w_kᵀ certificate with every c_k ≥ 0
(``psd-certificate``), else the principal minors' signs (``psd-minors``)."""

from __future__ import annotations

from ..strategies import prove_psd_certificate, prove_psd_minors
from .base import ProofStrategy
from .predicates import psd

PSD_CERTIFICATE = ProofStrategy("psd-certificate", prove_psd_certificate, psd)
PSD_MINORS = ProofStrategy("psd-minors", prove_psd_minors, psd)
