"""The version of shapeverify (one place; the package and its modules read it here)."""

__version__ = "0.1.0"
