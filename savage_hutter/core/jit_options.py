"""numba options shared by the kernels.

KERNEL: every kernel, cached, with numpy's error model (a division by zero gives inf/nan, no exception check).

NO_NRT: the compiled (non-parallel) kernels with branching per-cell code that allocate no arrays, with numba's
reference counting (NRT) switched off. numba increments and decrements the reference count of every array
argument of a call, and also at each call of an `inline="always"` function that its pruning pass cannot prove
balanced (it gives up on branching code), each time with an atomic instruction. In the per-cell code with
branches (the resting cells, the step faces, the static criterion, the held test) that cost more than the
arithmetic: counting the resting cells of a box through an inlined helper ran 8x slower than the same
expression written out, and the first step of a release at 600 x 600 went from 300 to 90 ms without it (see
BENCHMARKS.md). The arrays these kernels get are owned by their callers for the whole call, so no count is
needed; a kernel that allocates fails to compile with the option, so it cannot hide a leak.

The 1D kernels `interface_fluxes`, `lock_interfaces`, `stage_update` and `_finish_viscous` (core/chute1d.py) use
it too (the friction laws' stress functions take the parameter array): the 20 000-cell 1D benchmarks ran
1.15-1.38x faster, bit-identical.

Kept on KERNEL: the kernels that allocate, the parallel ones (their parfor launcher counts references itself;
with NRT off, the parallel `hold_faces` crashed), and the branch-free row loops that LLVM vectorises
(`_still_row` ran 1.3x slower with NRT off, for a reason not found; there the counts are pruned anyway).
"""
KERNEL = dict(cache=True, error_model="numpy")
NO_NRT = dict(KERNEL, _nrt=False)
