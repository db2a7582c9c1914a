r"""What a bdpt render costs before it starts: the range of max_depth, and memory and compile time.

Every depth is traced into the pass's one kernel (see :mod:`.integrator`), so its size grows with
the number of strategies (s, t), ~k²/2 at max_depth k. Measured on the Cornell box (phong, one
point light), the kernel holds 5,936, 18,171, 38,433 and 68,023 operations at max_depth 4, 8, 12
and 16, fitted within 6 % by ``OPS_PER_DEPTH2`` · k² + ``OPS_PER_DEPTH`` · k; LLVM compiled it in
3.8, 11, 21 and 56 s on this 2-core machine under load (about ``SECONDS_PER_OP`` each) and the
process grew by 34, 76, 137 and 207 MiB (about ``BYTES_PER_OP`` each). At ``MAX_DEPTH`` = 32 that
is ~0.25 M operations, ~3 minutes and ~0.8 GiB: the stated range stops there. max_depth = −1
(unbounded, and ``loop=true`` at any depth) uses the symbolic loops of :mod:`.loop` instead: two kernels
of ``LOOP_KERNEL_OPS`` operations together, compiled in ~1.2 s here, whatever the depth.

Besides the kernel, a render holds one pass's per-sample outputs (at least one sample of every
pixel, otherwise ``pass_bytes``) and its film: float64 sums of every channel per pixel, which with
``strategies`` (two RGB images per strategy) grows as k² too.
"""

from __future__ import annotations

from typing import NamedTuple

from local_shading.errors import InputError

MAX_DEPTH = 32
OPS_PER_DEPTH2 = 231       # kernel operations per max_depth², fitted (see the module docstring)
OPS_PER_DEPTH = 562
SECONDS_PER_OP = 8e-4      # LLVM compile time per kernel operation, measured here under load
BYTES_PER_OP = 3 << 10     # process growth per kernel operation while compiling
LOOP_KERNEL_OPS = 3545     # the two kernels of :mod:`.loop` (light walk 1,811, camera walk 1,734), any depth


class Estimate(NamedTuple):
    """The cost of one render, known before anything is allocated."""
    kernel_ops: int          # operations of the pass's kernel
    compile_seconds: float   # its compile time (0 once drjit has it cached)
    bytes: int               # memory: compiling the kernel, one pass's outputs and the film


def kernel_ops(max_depth: int) -> int:
    """Operations of the pass's kernel at ``max_depth`` (the fit of the module docstring)."""
    return OPS_PER_DEPTH2 * max_depth * max_depth + OPS_PER_DEPTH * max_depth


def estimate(max_depth: int, bytes_per_sample: int, channels: int, pixels: int, spp: int,
             pass_bytes: int, loop: bool = False) -> Estimate:
    """The cost of a render of ``pixels`` pixels at ``spp``: see :class:`Estimate`.

    ``bytes_per_sample``: one sample's memory in a pass; ``channels``: the film's channels per pixel;
    ``loop``: the symbolic-loop kernels of :mod:`.loop`, whose size does not depend on max_depth."""
    ops = LOOP_KERNEL_OPS if loop else kernel_ops(max_depth)
    smallest = bytes_per_sample if loop else bytes_per_sample * pixels   # a pass: some samples, or every pixel's
    one_pass = max(smallest, min(pass_bytes, bytes_per_sample * pixels * spp))
    film = 8 * channels * pixels
    return Estimate(ops, ops * SECONDS_PER_OP, ops * BYTES_PER_OP + one_pass + film)


def check_depth(max_depth: int, rr_depth: int) -> None:
    """Refuse (InputError, one line) a max_depth or rr_depth outside its stated range."""
    if max_depth != -1 and not 1 <= max_depth <= MAX_DEPTH:
        ops = kernel_ops(max(max_depth, 1))
        why = (f"an unrolled kernel of ~{ops:,} operations, ~{ops * SECONDS_PER_OP:.0f} s to compile; -1 has no bound "
               "and a kernel of fixed size" if max_depth > MAX_DEPTH else "a path has at least one segment")
        raise InputError(f"bdpt: max_depth must be -1 (unbounded, Russian roulette) or lie in 1..{MAX_DEPTH}, "
                         f"got {max_depth} ({why})")
    if rr_depth < 1:
        raise InputError(f"bdpt: rr_depth must be >= 1, got {rr_depth}")


def check_memory(cost: Estimate, limit: int) -> None:
    """Refuse (InputError, one line) a render whose estimated memory exceeds ``limit`` bytes."""
    if cost.bytes > limit:
        raise InputError(f"bdpt: this render needs ~{cost.bytes / 2**30:.3g} GiB (its kernel of "
                         f"~{cost.kernel_ops:,} operations, one pass and the film), more than the "
                         f"{limit / 2**30:.3g} GiB available; use a smaller max_depth or image, or "
                         "strategies=false")
