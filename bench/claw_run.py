"""One clawpack (pyclaw, Fortran kernels) run of the benchmark; prints one JSON line.

Runs inside bench/.venv-claw (see bench2d.py). Classic wave propagation, second order with
the minmod limiter (pyclaw's default; MC made spurious fast thin layers at the dry front,
3.5x more steps at 128^2), dimensionally split (an x sweep then a y sweep per time step: neither
sw_aug_2D nor shallow_hlle_2D has a transverse Riemann solver), cfl_desired 0.9 (cfl_max
1.0: a step above it is retaken). As GeoClaw's b4step2 does, cells thinner than the dry
tolerance (1e-3 m) are set to rest with h >= 0 before each step (numpy, inside the timing):
without it the dry front makes negative depths and the run blows up.

usage: python claw_run.py N SOLVER VARIANT     SOLVER: sw_aug_2D | shallow_hlle_2D,
                                               VARIANT: dry | wet
"""
import json
import resource
import sys
import time
from pathlib import Path

import numpy as np
from clawpack import pyclaw, riemann

sys.path.insert(0, str(Path(__file__).parent))
import problem  # noqa: E402


DRY_TOLERANCE = 1e-3     # m, GeoClaw's default


def zero_dry_cells(solver, state):
    q = state.q
    dry = q[0] < DRY_TOLERANCE
    q[0, dry] = np.maximum(q[0, dry], 0.0)
    q[1, dry] = q[2, dry] = 0.0


def make_solver(name: str):
    solver = pyclaw.ClawSolver2D(getattr(riemann, name))
    solver.kernel_language = "Fortran"
    solver.dimensional_split = True
    solver.order = 2
    solver.limiters = pyclaw.limiters.tvd.minmod
    solver.cfl_desired, solver.cfl_max = 0.9, 1.0
    solver.max_steps = 10 ** 7
    solver.before_step = zero_dry_cells
    solver.bc_lower[:] = solver.bc_upper[:] = [pyclaw.BC.wall, pyclaw.BC.wall]
    solver.aux_bc_lower[:] = solver.aux_bc_upper[:] = [pyclaw.BC.extrap, pyclaw.BC.extrap]
    return solver


def make_state(n: int, name: str, wet: bool):
    dims = [pyclaw.Dimension(0.0, problem.L, n, name=s) for s in ("x", "y")]
    domain = pyclaw.Domain(dims)
    num_aux = 1 if name == "sw_aug_2D" else 0            # aux[0] = bathymetry b
    state = pyclaw.State(domain, 3, num_aux=num_aux)
    state.problem_data["grav"] = problem.G
    state.problem_data["dry_tolerance"] = DRY_TOLERANCE
    state.problem_data["sea_level"] = 0.0
    if num_aux:
        state.aux[0] = 0.0
    state.q[0] = problem.initial_depth(n, wet).T          # pyclaw arrays are (x, y)
    state.q[1] = state.q[2] = 0.0
    return domain, state


def run(n: int, name: str, wet: bool) -> dict:
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    domain, state = make_state(n, name, wet)
    claw = pyclaw.Controller()
    claw.solution = pyclaw.Solution(state, domain)
    claw.solver = make_solver(name)
    claw.tfinal, claw.num_output_times = problem.T_END, 1
    claw.output_format, claw.keep_copy, claw.verbosity = None, False, 0
    start = time.perf_counter()
    claw.run()
    wall = time.perf_counter() - start
    steps = int(claw.solver.status["numsteps"])
    h = claw.solution.state.q[0]
    volume = float(h.sum() * (problem.L / n) ** 2)
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return dict(code="clawpack", solver=name, variant="wet" if wet else "dry", n=n,
                cells=n * n, steps=steps, stages=1, wall_s=wall,
                updates_per_s=n * n * steps / wall,
                stage_updates_per_s=n * n * steps / wall,
                volume_rel_err=abs(volume / problem.initial_volume(n, wet) - 1),
                h_min=float(h.min()), t_final=float(claw.solution.t),
                dt_min=float(claw.solver.status["dtmin"]),
                dt_max=float(claw.solver.status["dtmax"]),
                bytes_per_cell=(rss1 - rss0) * 1024 / (n * n))


if __name__ == "__main__":
    n, name, variant = int(sys.argv[1]), sys.argv[2], sys.argv[3]
    if variant not in ("dry", "wet"):
        sys.exit(f"variant {variant!r}: must be dry or wet")
    print(json.dumps(run(n, name, variant == "wet")))
