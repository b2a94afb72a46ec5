"""The CRTBP's DOP853 step with the STM for ``LANES`` trajectories side by side, one STM column
at a time: the layout of its workspace, the right-hand sides of a stage, and the generator of
its unrolled step (dynamics/crtbp_lanes_step.py, written by ``python -m
liaison_cli.dynamics.crtbp_lanes``).

The lanes integrator (dynamics/lanes.py) advances the 42 components of a state and its STM
together, stage by stage: each stage sums up to nine earlier stages over 336 numbers, and its
13 x 384 stage array (40 KB) fills the first-level cache. But the variational equations are
linear: given the state's stages, each column ``j`` of the STM obeys ``d(phi_j)/dt =
[[0, I], [G, Omega]] phi_j`` alone, ``G`` the gravity gradient at each stage. So the step first
integrates the state (6 components) through its 12 stages, keeping ``G`` at each, then the
six columns, ``COLUMNS_PER_PASS`` at a time, through their own 12 stages: 48 numbers a stage and
column, every stage sum one expression in registers, the whole workspace about 15 KB; the first
pass's columns ride along with the state's stages. The arithmetic is the lanes integrator's,
term for term and in its order (the stage sums four terms a pass, ``_stage_sum``; the
right-hand side of ``_crtbp_derivatives_lanes``), so the results are the same bit for bit
(tests/unit/dynamics/test_crtbp_lanes_step.py), 1.65-1.8x faster (docs/design/numba.md).

The step is generated, not written by hand, because each stage's sum has its own terms (the
tableau's nonzero coefficients): written out at constant offsets in one array, the loop over
the lanes is alias-free and LLVM vectorises it (numba runs LLVM's loop vectoriser only); with
run-time term counts or several arrays it stays scalar (docs/design/numba.md).
"""

from __future__ import annotations

import sys

import numba
import numpy as np

from liaison_cli.dynamics import dop853_tableau as _dop853

#: Trajectories side by side (the lanes integrator's ``LANES``; dynamics/lanes.py checks).
LANES = 8
_W = 6 * LANES  # one block: six components of every lane, component-major
_STAGES = _dop853.N_STAGES  # 12
# Workspace layout (``COLUMN_SCRATCH_SIZE`` numbers; component c of lane l at c * LANES + l):
O_Y = 0  # the state at the step's start
O_KX = O_Y + _W  # the state's stage derivatives, stage s at O_KX + s * _W
O_G = O_KX + _STAGES * _W  # g00 g01 g02 g11 g12 g22 of the gravity gradient at each stage
#: STM columns integrated side by side (independent dependency chains for the out-of-order core)
COLUMNS_PER_PASS = 1
O_YC = O_G + _STAGES * _W  # the pass's STM columns at the step's start, column m at O_YC + m * _W
O_KC = O_YC + COLUMNS_PER_PASS * _W  # their stage derivatives, column m's stage s at
# O_KC + (m * _STAGES + s) * _W
O_MU = O_KC + COLUMNS_PER_PASS * _STAGES * _W  # each lane's mass ratio (staged by the caller)


def stage_coefficients() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The nonzero coefficients of the tableau's rows 1-11 and of its weights (row 12), as the
    lanes integrator sums them: ``(nnz (13,), idx (13, 12), coef (13, 12), flat)``, ``flat``
    every row's coefficients one after the other (the step's ``h * flat``, its locals ``a0``...)."""
    A = np.asarray(_dop853.A, dtype=np.float64)[:_STAGES, :_STAGES]
    B = np.asarray(_dop853.B, dtype=np.float64)
    nnz = np.zeros(_STAGES + 1, dtype=np.int64)
    idx = np.zeros((_STAGES + 1, _STAGES), dtype=np.int64)
    coef = np.zeros((_STAGES + 1, _STAGES))
    for s in range(1, _STAGES + 1):
        row = B if s == _STAGES else A[s, :s]
        js = np.flatnonzero(row)
        nnz[s] = js.size
        idx[s, : js.size] = js
        coef[s, : js.size] = row[js]
    flat = np.concatenate([coef[s, : nnz[s]] for s in range(1, _STAGES + 1)])
    return nnz, idx, coef, flat


_NNZ, _IDX, _COEF, COEFFICIENTS = stage_coefficients()
#: Length of the step's workspace.
COLUMN_SCRATCH_SIZE = O_MU + LANES


@numba.njit(cache=True, error_model="numpy", inline="always")
def crtbp_lane_rates(mu, x0, x1, x2, v0, v1, v2):
    """The CRTBP acceleration and gravity gradient of one lane, as numbers (so that a loop over
    the lanes that calls it still vectorises): ``(a0, a1, a2, g00, g01, g02, g11, g12, g22)``,
    ``G`` the gradient of the gravity and centrifugal terms, taken symmetric (the formulas of
    ``crtbp.crtbp_acceleration_partials``; numpy's error model: a zero distance gives inf/NaN).
    ``lanes._crtbp_derivatives_lanes`` and :func:`state_stage` both take them from here."""
    dx1 = x0 + mu
    dx2 = x0 - 1.0 + mu
    rho = x1 * x1 + x2 * x2
    r1sq = dx1 * dx1 + rho
    r2sq = dx2 * dx2 + rho
    r1 = np.sqrt(r1sq)
    r2 = np.sqrt(r2sq)
    c1 = (1.0 - mu) / (r1sq * r1)
    c2 = mu / (r2sq * r2)
    a0 = 2.0 * v1 + x0 - c1 * dx1 - c2 * dx2
    a1 = -2.0 * v0 + x1 - (c1 + c2) * x1
    a2 = -(c1 + c2) * x2
    k1 = 3.0 * c1 / r1sq
    k2 = 3.0 * c2 / r2sq
    cc = c1 + c2
    g00 = k1 * dx1 * dx1 + k2 * dx2 * dx2 - cc + 1.0
    g01 = k1 * dx1 * x1 + k2 * dx2 * x1
    g02 = k1 * dx1 * x2 + k2 * dx2 * x2
    g11 = k1 * x1 * x1 + k2 * x1 * x1 - cc + 1.0
    g12 = k1 * x1 * x2 + k2 * x1 * x2
    g22 = k1 * x2 * x2 + k2 * x2 * x2 - cc
    return a0, a1, a2, g00, g01, g02, g11, g12, g22


@numba.njit(cache=True, error_model="numpy", inline="always")
def state_stage(S, lane, o, x0, x1, x2, v0, v1, v2):
    """Lane ``lane``'s CRTBP state derivative at the stage input ``(x, v)`` into ``S[O_KX + o:]``
    and its gravity gradient into ``S[O_G + o:]`` (``o = s * 6 * LANES``), by
    :func:`crtbp_lane_rates`."""
    a0, a1, a2, g00, g01, g02, g11, g12, g22 = crtbp_lane_rates(
        S[O_MU + lane], x0, x1, x2, v0, v1, v2
    )
    k = O_KX + o + lane
    S[k] = v0
    S[k + LANES] = v1
    S[k + 2 * LANES] = v2
    S[k + 3 * LANES] = a0
    S[k + 4 * LANES] = a1
    S[k + 5 * LANES] = a2
    g = O_G + o + lane
    S[g] = g00
    S[g + LANES] = g01
    S[g + 2 * LANES] = g02
    S[g + 3 * LANES] = g11
    S[g + 4 * LANES] = g12
    S[g + 5 * LANES] = g22


@numba.njit(cache=True, error_model="numpy", inline="always")
def column_stage(S, lane, o, kc, p0, p1, p2, q0, q1, q2):
    """Lane ``lane``'s derivative of one STM column at the stage input ``(p, q)`` into
    ``S[kc + o:]``, with the stage's gravity gradient from ``S[O_G + o:]``: the formulas of
    ``lanes._crtbp_derivatives_lanes``, in its order."""
    g = O_G + o + lane
    g00 = S[g]
    g01 = S[g + LANES]
    g02 = S[g + 2 * LANES]
    g11 = S[g + 3 * LANES]
    g12 = S[g + 4 * LANES]
    g22 = S[g + 5 * LANES]
    k = kc + o + lane
    S[k] = q0
    S[k + LANES] = q1
    S[k + 2 * LANES] = q2
    S[k + 3 * LANES] = g00 * p0 + g01 * p1 + g02 * p2 + 2.0 * q1
    S[k + 4 * LANES] = g01 * p0 + g11 * p1 + g12 * p2 - 2.0 * q0
    S[k + 5 * LANES] = g02 * p0 + g12 * p1 + g22 * p2


# ---------------------------------------------------------------------------------------------
# The generator of dynamics/crtbp_lanes_step.py
# ---------------------------------------------------------------------------------------------


def _stage_sum(start: str, k_base: int, s: int, c: int) -> str:
    """``_stage_sum``'s expression for component ``c`` of a lane at stage (or weights row)
    ``s``: ``start`` plus the terms four to a pass, ``(((a0 K0 + a1 K1) + (a2 K2 + a3 K3)))``,
    each pass added to the sum of the ones before."""
    first = int(sum(_NNZ[1:s]))  # this row's first coefficient in COEFFICIENTS
    expr = start
    p = 0
    while p < _NNZ[s]:
        r = min(_NNZ[s] - p, 4)
        t = [
            f"a{first + p + i} * S[{k_base + _IDX[s, p + i] * _W + c * LANES} + lane]"
            for i in range(r)
        ]
        if r == 4:
            term = f"({t[0]} + {t[1]}) + ({t[2]} + {t[3]})"
        elif r == 3:
            term = f"({t[0]} + {t[1]}) + {t[2]}"
        elif r == 2:
            term = f"{t[0]} + {t[1]}"
        else:
            term = t[0]
        expr = f"({expr}) + ({term})" if p else f"{expr} + ({term})"
        p += r
    return expr


def _stage_lines(blocks: list[tuple[str, int, int]], indent: str) -> list[str]:
    """Each stage's loop over the lanes: for every block ``(fn, in_base, k_base)`` (the state:
    ``state_stage``, or one of the pass's columns: ``column_stage``) ``fn`` at its stage
    input, in the order given."""
    lines = []
    for s in range(_STAGES):
        lines.append(f"{indent}# stage {s}")
        lines.append(f"{indent}for lane in range({LANES}):")
        for fn, in_base, k_base in blocks:
            args = []
            for c in range(6):
                start = f"S[{in_base + c * LANES} + lane]"
                args.append(start if s == 0 else _stage_sum(start, k_base, s, c))
            lines.append(f"{indent}    {fn}(")
            where = f"{s * _W}" if fn == "state_stage" else f"{s * _W}, {k_base}"
            lines.append(f"{indent}        S, lane, {where},")
            lines += [f"{indent}        {a}," for a in args]
            lines.append(f"{indent}    )")
    return lines


def step_source() -> str:
    """The text of dynamics/crtbp_lanes_step.py."""
    n_coef = int(COEFFICIENTS.size)
    lines = [
        '"""Generated by ``python -m liaison_cli.dynamics.crtbp_lanes`` (its module doc says',
        "what and why): do not edit; tests/unit/dynamics/test_crtbp_lanes_step.py checks that",
        'it is what the generator writes."""',
        "",
        "# ruff: noqa: E501",
        "import numba",
        "",
        "from liaison_cli.dynamics.crtbp_lanes import COEFFICIENTS, column_stage, state_stage",
        "",
        "",
        '@numba.njit(cache=True, error_model="numpy")',
        "def crtbp_lanes_step(y, h, S):",
        '    """One DOP853 step of length ``h`` of the lanes integrator\'s ``y`` (42 x LANES,',
        "    component-major: the state, then the row-major STM) for the CRTBP, in place; ``S``",
        "    the workspace (crtbp_lanes.COLUMN_SCRATCH_SIZE), its lanes' mass ratios at O_MU.",
        '    """',
        "    # h times the nonzero coefficients, in locals (loaded from S inside the loops, they",
        "    # kept LLVM from vectorising them)",
        *[f"    a{m} = h * COEFFICIENTS[{m}]" for m in range(n_coef)],
        f"    for m in range({_W}):",
        f"        S[{O_Y} + m] = y[m]",
    ]
    P = COLUMNS_PER_PASS
    columns = [("column_stage", O_YC + m * _W, O_KC + m * _STAGES * _W) for m in range(P)]

    def pass_lines(j0: str, indent: str) -> list[str]:
        """Columns j0 .. j0 + P - 1 copied in, or (after their stages) their weights' sums
        into the workspace (stores into y at a run-time column stayed scalar) and out."""
        copy_in = [
            f"{indent}for m in range({P}):",
            f"{indent}    for i in range(6):",
            f"{indent}        for lane in range({LANES}):",
            f"{indent}            S[{O_YC} + m * {_W} + i * {LANES} + lane] = "
            f"y[(6 + 6 * i + {j0} + m) * {LANES} + lane]",
        ]
        out = [f"{indent}for lane in range({LANES}):"]
        for _, in_base, k_base in columns:
            for c in range(6):
                value = _stage_sum(f"S[{in_base + c * LANES} + lane]", k_base, _STAGES, c)
                out.append(f"{indent}    S[{in_base + c * LANES} + lane] = {value}")
        out += [
            f"{indent}for m in range({P}):",
            f"{indent}    for i in range(6):",
            f"{indent}        for lane in range({LANES}):",
            f"{indent}            y[(6 + 6 * i + {j0} + m) * {LANES} + lane] = "
            f"S[{O_YC} + m * {_W} + i * {LANES} + lane]",
        ]
        return copy_in, out

    # the first pass's columns ride along with the state's stages (each needs the stage's
    # gravity gradient only), so that their work hides the state's sqrt and division latency
    copy_in, out = pass_lines("0", "    ")
    lines += copy_in
    lines += _stage_lines([("state_stage", O_Y, O_KX), *columns], "    ")
    lines += out
    copy_in, out = pass_lines("j0", "        ")
    lines.append(f"    for j0 in range({P}, 6, {P}):  # columns j0 .. j0 + {P - 1}: 6 + 6 i + j")
    lines += copy_in
    lines += _stage_lines(columns, "        ")
    lines += out
    lines.append(f"    for lane in range({LANES}):")
    for c in range(6):
        value = _stage_sum(f"S[{O_Y + c * LANES} + lane]", O_KX, _STAGES, c)
        lines.append(f"        S[{O_Y + c * LANES} + lane] = {value}")
    lines.append(f"    for m in range({_W}):")
    lines.append(f"        y[m] = S[{O_Y} + m]")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # python -m liaison_cli.dynamics.crtbp_lanes [path]
    from pathlib import Path

    default = Path(__file__).with_name("crtbp_lanes_step.py")
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else default
    target.write_text(step_source())
    print(f"wrote {target}")
