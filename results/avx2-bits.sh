# Sourced by the campaign scripts: pin a run to the bits of an AVX2 machine on any x86-64 CPU,
# OpenBLAS's Haswell kernel and NumPy without its AVX-512 loops (which round float64 exp and log
# otherwise). Every committed navigation and policy-gradient run, and the shipped hopper set,
# has these bits (SPEC.md section 3, "Bit for bit"). NumPy refuses the variable on other CPUs.
export OPENBLAS_CORETYPE=Haswell NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"
