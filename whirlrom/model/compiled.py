"""Compiled CasADi functions: C code built by the system C compiler in the background.

CasADi evaluates an SX function in its virtual machine; the same function generated as C and
compiled runs several times faster (the propeller ODE of the flap reference model: about 6x).
Compiling takes seconds, so it never blocks: :class:`CompiledFunctions` hands out the virtual-
machine functions at once and starts a separate process (:mod:`whirlrom.model._build_c`) that
generates the C code of the functions (and of the Jacobians asked for), compiles it with
``gcc`` and links a shared library; from the next call on that finds the library ready, the
compiled functions are used. The generated code performs the same floating-point operations
in the same order as the virtual machine (``-O1 -ffp-contract=off``, no fast-math), so results
do not depend on which of the two ran (the tests compare them).

Fallback and control
--------------------
Without ``gcc`` on the ``PATH``, with ``WHIRLROM_COMPILE=0``, or when a build fails (logged
with the compiler's message), the virtual machine is used throughout: slower, same results.

Caches
------
Per process: one build per distinct set of functions (key: SHA-256 of the serialized
functions, the Jacobian choice, the compiler's version and flags, and the CasADi version).
On disk, optionally: with a cache directory (:func:`whirlrom.cache.cache_directory`,
``WHIRLROM_CACHE``) libraries are built into ``<cache>/compiled/`` and found there by later
processes; otherwise into a temporary directory of the process, removed at exit. Worker
processes started by :mod:`whirlrom.parallel` also look into their parent's directory
(``WHIRLROM_COMPILED_DIRS``).
"""

from __future__ import annotations

import atexit
import hashlib
import json
import logging
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import casadi as ca

from .. import cache as _cache

__all__ = ["CompiledFunctions", "compiled_functions", "compiler", "compile_directory", "ENV_COMPILE",
           "ENV_DIRS", "wait_all"]

log = logging.getLogger(__name__)

ENV_COMPILE = "WHIRLROM_COMPILE"
"""``0`` (or ``off``, ``no``, ``false``): never compile, use CasADi's virtual machine."""

ENV_DIRS = _cache.ENV_COMPILED_DIRS
"""Extra directories (``os.pathsep``-separated) searched for libraries built elsewhere."""

FLAGS = ("-O1", "-fPIC", "-ffp-contract=off", "-fno-fast-math")
"""Compiler flags of the functions: -O1 compiles the large generated functions in seconds (-O2
and -Os take much longer for little gain); no contraction into fused multiply-adds and no
fast-math, so that the compiled code rounds exactly as the virtual machine."""

JACOBIAN_FLAGS = ("-O0", "-fPIC", "-ffp-contract=off", "-fno-fast-math")
"""Flags of the Jacobians: evaluated a few hundred times per simulation against thousands of
function calls, and several times larger, they are not worth -O1's compile time."""

_BUILD_SCRIPT = Path(__file__).with_name("_build_c.py")
_lock = threading.RLock()
_registry: dict[str, CompiledFunctions] = {}
_state: dict = {"pid": None, "compiler": None, "compiler_id": None}


def _reset_after_fork() -> None:
    """A forked child inherits the parent's registry, whose build processes it cannot wait
    for: start afresh (libraries the parent finished are found again on disk)."""
    if _state["pid"] != os.getpid():
        _registry.clear()
        _state.update(pid=os.getpid())


def _stop_builds_at_exit() -> None:
    """Stop this process's unfinished background builds when the interpreter exits: their
    results would go unused (the next process builds or finds its own), and a build left
    running outlives its parent and writes into a directory that is being removed."""
    if _state["pid"] != os.getpid():
        return
    for entry in list(_registry.values()):
        proc = getattr(entry, "_proc", None)
        if proc is None or proc.poll() is not None:
            continue
        for sig, wait in ((signal.SIGTERM, 5.0), (getattr(signal, "SIGKILL", signal.SIGTERM), None)):
            try:
                if hasattr(os, "killpg"):
                    os.killpg(proc.pid, sig)
                else:  # no process groups (Windows): the build script alone
                    proc.terminate()
            except (ProcessLookupError, PermissionError):
                break
            try:
                proc.wait(wait)
                break
            except subprocess.TimeoutExpired:
                continue
        entry._proc = None
        shutil.rmtree(entry._work, ignore_errors=True)


def _register_exit_hook() -> None:
    # registered after the first build directory exists: atexit runs last-in first-out, so the
    # builds stop before the process's temporary compile directory is removed
    if not _state.get("exit_hook"):
        atexit.register(_stop_builds_at_exit)
        _state["exit_hook"] = True


def compiler() -> str | None:
    """Path of the C compiler used (``gcc``), or None (not found, or ``WHIRLROM_COMPILE=0``)."""
    if os.environ.get(ENV_COMPILE, "").strip().lower() in ("0", "off", "no", "false"):
        return None
    with _lock:
        if _state["compiler"] is None:
            path = shutil.which("gcc")
            ident = ""
            if path is not None:
                try:
                    out = subprocess.run([path, "-dumpfullversion", "-dumpmachine"], capture_output=True,
                                         text=True, timeout=30, check=True)
                    ident = " ".join(out.stdout.split())
                except (OSError, subprocess.SubprocessError) as exc:
                    log.info("gcc at %s is not usable (%s): CasADi's virtual machine is used", path, exc)
                    path = None
            _state["compiler"] = path or ""
            _state["compiler_id"] = ident
        return _state["compiler"] or None


def compile_directory() -> Path:
    """Where this process builds libraries (:func:`whirlrom.cache.compiled_code_directory`)."""
    with _lock:
        _reset_after_fork()
    return _cache.compiled_code_directory()


def _search_directories() -> list[Path]:
    dirs = [compile_directory()]
    for d in os.environ.get(ENV_DIRS, "").split(os.pathsep):
        if d and Path(d).is_dir() and Path(d) not in dirs:
            dirs.append(Path(d))
    return dirs


class CompiledFunctions:
    """A set of CasADi functions evaluated by the virtual machine until their compiled version
    is built (in the background), then by the compiled code.

    Parameters
    ----------
    functions : dict of str -> casadi.Function
        SX functions by name (the name must equal the function's own name).
    jacobians : tuple of str
        Names of the functions whose Jacobian is compiled too (CasADi's ``jacobian()``;
        solvers such as CVODES need it). Mark inputs that need no derivative with the
        function option ``is_diff_in``; the Jacobian then has no columns for them.
    label : str
        Shown in log messages.
    """

    def __init__(self, functions: dict, jacobians: tuple[str, ...] = (), label: str = ""):
        for name, fun in functions.items():
            if fun.name() != name:
                raise ValueError(f"function {fun.name()!r} registered as {name!r}: names must match")
        unknown = set(jacobians) - set(functions)
        if unknown:
            raise ValueError(f"jacobians: {sorted(unknown)} are not among the functions {sorted(functions)}")
        self.label = label or ",".join(functions)
        self._sx = dict(functions)
        self._jacobians = tuple(jacobians)
        self._vm = dict(functions)
        self._compiled: dict | None = None
        self._proc = None
        self._log_path = None
        self.status = "virtual machine"
        self.key = self._key()
        self._start()

    def _key(self) -> str:
        cc = compiler()
        h = hashlib.sha256()
        for name in sorted(self._sx):
            h.update(name.encode())
            h.update(self._sx[name].serialize().encode())
        h.update(json.dumps([sorted(self._jacobians), list(FLAGS), list(JACOBIAN_FLAGS),
                             _state["compiler_id"] if cc else "",
                             ca.__version__]).encode())
        return h.hexdigest()[:40]

    # ---- the build ----------------------------------------------------------------------
    def _library_name(self) -> str:
        return f"whirlrom_{self.key}.so"

    def _start(self) -> None:
        cc = compiler()
        if cc is None:
            self.status = "virtual machine (no C compiler)"
            return
        for d in _search_directories():
            lib = d / self._library_name()
            if lib.exists() and self._load(lib):
                return
        dest = compile_directory() / self._library_name()
        work = tempfile.mkdtemp(prefix="build-", dir=dest.parent)
        items = []
        for k, (name, fun) in enumerate(sorted(self._sx.items())):
            file = f"f{k}.casadi"
            fun.save(os.path.join(work, file))
            items.append({"file": file, "name": name, "jacobian": name in self._jacobians})
        spec = {"work_dir": work, "functions": items, "compiler": cc, "flags": list(FLAGS),
                "jacobian_flags": list(JACOBIAN_FLAGS), "destination": str(dest), "jobs": 2}
        spec_path = os.path.join(work, "spec.json")
        with open(spec_path, "w") as fh:
            json.dump(spec, fh)
        self._log_path = os.path.join(work, "build.log")
        self._work = work
        self._dest = dest
        with open(self._log_path, "w") as logf:
            # a session of its own: the build and its compiler processes stop as one group
            self._proc = subprocess.Popen([sys.executable, str(_BUILD_SCRIPT), spec_path], stdout=logf,
                                          stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                          start_new_session=True)
        _register_exit_hook()
        self.status = "compiling"
        log.info("compiling %s in the background (%s)", self.label, dest.name)

    def _load(self, lib: Path) -> bool:
        try:
            self._compiled = {name: ca.external(name, str(lib)) for name in self._sx}
        except RuntimeError as exc:
            log.warning("compiled library %s of %s does not load (%s); using CasADi's virtual machine",
                        lib, self.label, exc)
            self._compiled = None
            self.status = "virtual machine (library did not load)"
            return False
        self.status = "compiled"
        log.info("%s: compiled code loaded from %s", self.label, lib)
        return True

    def poll(self) -> str:
        """Check the background build; load the library when it is ready. Returns :attr:`status`."""
        proc = self._proc
        if proc is None or proc.poll() is None:
            return self.status
        self._proc = None
        if proc.returncode == 0 and self._dest.exists():
            self._load(self._dest)
        else:
            try:
                msg = Path(self._log_path).read_text()[-2000:]
            except OSError:
                msg = ""
            log.warning("compiling %s failed (exit %s); CasADi's virtual machine is used. %s",
                        self.label, proc.returncode, msg)
            self.status = "virtual machine (build failed)"
        shutil.rmtree(self._work, ignore_errors=True)
        return self.status

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the background build (if any); True when compiled code is in use.

        Parameters
        ----------
        timeout : float, optional
            Seconds to wait at most (None: until done).
        """
        proc = self._proc
        if proc is not None:
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                return False
        self.poll()
        return self._compiled is not None

    def get(self, name: str) -> ca.Function:
        """The function ``name``: compiled if ready, else the virtual-machine version.

        Parameters
        ----------
        name : str
            Function name.
        """
        if self._proc is not None:
            self.poll()
        if self._compiled is not None:
            return self._compiled[name]
        return self._vm[name]

    @property
    def compiled(self) -> bool:
        """Whether the compiled code is in use now."""
        if self._proc is not None:
            self.poll()
        return self._compiled is not None


def compiled_functions(functions: dict, jacobians: tuple[str, ...] = (),
                       label: str = "") -> CompiledFunctions:
    """The process-wide :class:`CompiledFunctions` of ``functions`` (built once per key).

    Parameters
    ----------
    functions : dict of str -> casadi.Function
        SX functions by name.
    jacobians : tuple of str
        Functions whose Jacobian is compiled too.
    label : str
        For log messages.
    """
    probe = CompiledFunctions.__new__(CompiledFunctions)
    probe._sx, probe._jacobians = dict(functions), tuple(jacobians)
    key = probe._key()
    with _lock:
        _reset_after_fork()
        entry = _registry.get(key)
        if entry is None:
            entry = CompiledFunctions(functions, jacobians, label)
            _registry[key] = entry
        return entry


def wait_all(timeout: float | None = None) -> bool:
    """Wait for every background build of this process; True if all use compiled code.

    Parameters
    ----------
    timeout : float, optional
        Seconds to wait per build at most.
    """
    with _lock:
        entries = list(_registry.values())
    return all([e.wait(timeout) for e in entries])
