"""What compiling the fast path's rollout and sensitivity (CasADi code generation, as the
plane functions are, `planning/compiled.py`) would cost and give, at horizon N:

    python docs/bench/session12/rollout_compile.py [N]

Prints the CPU time a call of CasADi's virtual machine and of the function built at -O0,
-O1 and -O2 (with `-ffp-contract=off`), and each build's wall time. Needs `cc`.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from muacp.models.vehicle import MODELS, VehicleGeometry
from muacp.planning.qp import Buffered


def rollout(n: int) -> ca.Function:
    """The fast path's rollout with its sensitivity, as `sqp.build_fast` declares it."""
    u, z0 = ca.SX.sym("U", 2 * n), ca.SX.sym("z0", 4)
    zs, z = [], z0
    for k in range(n):
        z = MODELS["exact"](z, u[2 * k : 2 * k + 2], VehicleGeometry(), 0.05)
        zs.append(z)
    states = ca.vertcat(*zs)
    return ca.Function("fast_rollout", [u, z0], [states, ca.densify(ca.jacobian(states, u))])


def per_call(fn: ca.Function, n: int, calls: int = 2000) -> float:
    buf = Buffered(fn)
    u, z0 = np.full(2 * n, 0.05), np.array([0.0, 0.0, 0.0, 15.0])
    start = time.process_time()
    for _ in range(calls):
        buf(u, z0)
    return (time.process_time() - start) / calls * 1e3


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    fn = rollout(n)
    print(f"N = {n}: virtual machine {per_call(fn, n):.4f} ms a call")
    gen = ca.CodeGenerator("fast_rollout", {"with_header": False})
    gen.add(fn)
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / "rollout.c"
        source.write_text(gen.dump())
        for opt in ("-O0", "-O1", "-O2"):
            target = Path(tmp) / f"rollout{opt}.so"
            start = time.time()
            cmd = ["cc", opt, "-fPIC", "-shared", "-ffp-contract=off", "-o", str(target)]
            subprocess.run([*cmd, str(source), "-lm"], check=True)
            built = time.time() - start
            lib = ca.external("fast_rollout", str(target))
            print(f"  {opt}: built in {built:.1f} s, {per_call(lib, n):.4f} ms a call")


if __name__ == "__main__":
    main()
