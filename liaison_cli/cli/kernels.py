"""Whether this installation's numba kernels still need compiling (docs/design/numba.md)."""

from __future__ import annotations


def kernels_need_compiling() -> bool:
    """Return True if a main kernel has no entry in numba's cache for this installation's
    sources (the first run compiles, about two minutes); False when all have one, or when numba's
    cache cannot be inspected (then nothing is announced).

    Reads numba's cache index (``Dispatcher._cache._cache_file._load_index``, which is empty
    for a missing or stale index): a private numba API, so any failure means "unknown".
    """
    try:
        from liaison_cli.analysis import crlb
        from liaison_cli.dynamics import propagate
        from liaison_cli.estimation import batch_filter

        kernels = (
            propagate._propagate_batch,
            batch_filter._run_filter_kernel,
            crlb._recursion_kernel,
        )
        return any(not kernel._cache._cache_file._load_index() for kernel in kernels)
    except Exception:  # numba's internals moved: say nothing rather than fail
        return False
