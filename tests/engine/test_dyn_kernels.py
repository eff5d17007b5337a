"""The compiled kernels are cached on disk: a second process loads them instead of compiling."""

import json
import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
CODE = """
import json, numpy as np
from engine.models import custom_model
from engine import kernels
m = custom_model(["u", "v"], {"k": 2.0}, {"u": "v", "v": "-k*u"})
mod = kernels.load(m, np.eye(2))
out = mod.rhs(np.array([1.0, 3.0]), np.array([2.0]))
print(json.dumps({"rhs": out.tolist(), "hits": sum(mod.rhs.stats.cache_hits.values()),
                  "misses": sum(mod.rhs.stats.cache_misses.values()), "file": mod.__file__}))
"""


def _run(kdir):
    env = dict(os.environ, SYNCPIN_KERNEL_DIR=str(kdir))
    out = subprocess.run([sys.executable, "-c", CODE], cwd=ROOT, env=env, capture_output=True, text=True,
                         check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_second_process_hits_the_disk_cache(tmp_path):
    first = _run(tmp_path)
    assert first["rhs"] == [3.0, -2.0]
    assert first["misses"] == 1 and first["hits"] == 0
    assert os.path.dirname(first["file"]) == str(tmp_path)
    second = _run(tmp_path)
    assert second["rhs"] == [3.0, -2.0]
    assert second["hits"] == 1 and second["misses"] == 0
