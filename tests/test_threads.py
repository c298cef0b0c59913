"""The lab pins BLAS to one thread, so a report does not depend on the machine's core count."""

from __future__ import annotations

import os
import subprocess
import sys


def test_importing_the_lab_pins_blas_to_one_thread_unless_the_caller_chose() -> None:
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    code = (
        "import lab, numpy, threadpoolctl;"
        "print(max(p['num_threads'] for p in threadpoolctl.threadpool_info()))"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "1"
    env["OPENBLAS_NUM_THREADS"] = "2"
    code = "import os, lab; print(os.environ['OPENBLAS_NUM_THREADS'])"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.strip() == "2"
