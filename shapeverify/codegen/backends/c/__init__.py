"""The C backend: :mod:`.printer` (CasADi kernels printed as C99 in float or double),
``templates/`` (controller, header, harness, team integrator, CMake and the Cortex-M4F
startup), :mod:`.toolchain` (host and arm-none-eabi builds, the golden round trip, the
footprint and float checks).  :mod:`shapeverify.codegen.emit` composes them."""
