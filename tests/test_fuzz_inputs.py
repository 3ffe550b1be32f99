"""The bad-input survey of studies/fuzz_inputs.py as a regression guard: every case must end
in a clear error (or, where the input is legal but doubtful, a warning), naming the offending
argument, key or path; nothing cryptic, silent or hanging."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "studies" / "fuzz_inputs.py"


@pytest.mark.slow
def test_every_bad_input_gets_a_clear_answer():
    spec = importlib.util.spec_from_file_location("whirlrom_fuzz_inputs", SCRIPT)
    fuzz = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = fuzz  # dataclasses and pickling look the module up by name
    try:
        spec.loader.exec_module(fuzz)
        fuzz.CASES.clear()
        fuzz.build_cases()
        bad = []
        for cls, name, fn, names, expect in fuzz.CASES:
            outcome, detail, _ = fuzz.run_case(fn, names, expect)
            ok = outcome == "clear" or (outcome == "warned" and expect == "warn")
            if not ok:
                bad.append((cls, name, outcome, detail[:200]))
        assert len(fuzz.CASES) > 500
        assert bad == []
    finally:
        if "fuzz" in locals() and hasattr(fuzz, "workdir"):
            import shutil

            shutil.rmtree(fuzz.workdir(), ignore_errors=True)
        sys.modules.pop(spec.name, None)
