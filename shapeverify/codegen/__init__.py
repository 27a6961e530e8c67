"""C code generation of the per-robot controllers (issue: embedded C)."""
