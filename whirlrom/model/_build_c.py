"""Build a shared library from serialized CasADi functions (run as a script by
:mod:`whirlrom.model.compiled`, in a process of its own so that code generation and the C
compiler never hold up the caller).

Usage: ``python _build_c.py SPEC.json``. The spec names the serialized functions (``.casadi``
files), which of them get their Jacobian compiled too (``jac_<name>``, CasADi's derivative
naming, so that :func:`casadi.external` finds it), the compiler and its flags, and the
destination. Each function is written to its own C file so that the files compile in parallel
(``jobs``), the Jacobians with their own flags (``jacobian_flags``); the library is linked
next to the destination under a temporary name and moved into place with
:func:`os.replace` (atomic: concurrent builders of the same library each leave a complete
file). This file imports only CasADi and the standard library.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor


def _cse(fun):
    import casadi as ca

    ins = fun.sx_in()
    return ca.Function(fun.name(), ins, fun.call(ins), fun.name_in(), fun.name_out(), {"cse": True})


def build(spec: dict) -> str:
    import casadi as ca

    work = spec["work_dir"]
    units = []
    for item in spec["functions"]:
        fun = ca.Function.load(os.path.join(work, item["file"]))
        units.append((fun, spec["flags"]))
        if item.get("jacobian"):
            units.append((_cse(fun.jacobian()), spec.get("jacobian_flags", spec["flags"])))
    sources = []
    for fun, flags in units:
        name = f"{fun.name()}.c"
        gen = ca.CodeGenerator(name, {"with_header": False})
        gen.add(fun)
        path = os.path.join(work, name)
        with open(path, "w") as fh:
            fh.write(gen.dump())
        sources.append((path, flags))

    def compile_one(item):
        src, flags = item
        obj = src[:-2] + ".o"
        subprocess.run([spec["compiler"], *flags, "-c", src, "-o", obj], check=True,
                       capture_output=True, text=True)
        return obj

    # the largest files first, so that the parallel builds end together
    sources.sort(key=lambda item: -os.path.getsize(item[0]))
    with ThreadPoolExecutor(max_workers=max(1, int(spec.get("jobs", 1)))) as pool:
        objects = list(pool.map(compile_one, sources))
    dest = spec["destination"]
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(dest), prefix=".build.", suffix=".so")
    os.close(fd)
    try:
        subprocess.run([spec["compiler"], "-shared", *objects, "-o", tmp], check=True,
                       capture_output=True, text=True)
        os.chmod(tmp, 0o755)
        os.replace(tmp, dest)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return dest


def main(argv) -> int:
    with open(argv[1]) as fh:
        spec = json.load(fh)
    try:
        build(spec)
    except subprocess.CalledProcessError as exc:
        tail = (exc.stderr or "")[-4000:]
        sys.stderr.write(f"{' '.join(exc.cmd[:2])} failed ({exc.returncode}):\n{tail}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
