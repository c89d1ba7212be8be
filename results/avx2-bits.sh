# Sourced by the campaign scripts: pin a run to the bits of an AVX2 machine on any x86-64 CPU,
# OpenBLAS's Haswell kernel and NumPy without its AVX-512 loops (which round float64 exp and log
# otherwise). Every committed navigation and policy-gradient run, and the shipped hopper set,
# has these bits (SPEC.md section 3, "Bit for bit"). Naming a NumPy target the CPU lacks is
# allowed. Other CPUs (ARM) have neither the kernel nor the targets, so nothing is set there and
# a note says that their runs cannot match the committed bits.
case "$(uname -m)" in
    x86_64|amd64)
        export OPENBLAS_CORETYPE=Haswell NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR" ;;
    *)
        echo "note: $(uname -m) is not x86-64: these runs cannot have the committed runs' bits" >&2 ;;
esac
