"""`import teletune` is light (issue 17, fast start): the import and a light command (stability)
map neither teletune._commands (the commands with Ceres, NLopt, FFTW, KDL, PLplot) nor those
libraries, nor import numpy; a plug-in command then loads them. Run in a fresh interpreter (the
test process has numpy and the other tests' modules)."""
import json
import subprocess
import sys

# Not mapped by the import nor by stability(): the parts loaded on first use, and what only
# _commands links.
HEAVY = ("teletune/_commands", "teletune/_controllers", "libnlopt", "libplplot", "libfftw3", "liborocos-kdl", "libmatio",
         "libhdf5", "libglog")

PROBE = r"""
import json, sys, time
def mapped():
    return sorted({l.split()[5] for l in open('/proc/self/maps') if len(l.split()) >= 6 and '.so' in l.split()[5]})
t0 = time.perf_counter()
import teletune
t1 = time.perf_counter()
after_import = mapped()
r = teletune.stability(bm=4, ms=1, bs=10, ks=20, kp=1, kf=0.3, delay=0.1)
after_stability = mapped()
numpy_loaded = 'numpy' in sys.modules
c = teletune.run("check-config", "--help")
after_plugin = mapped()
print(json.dumps(dict(import_ms=1e3 * (t1 - t0), after_import=after_import, after_stability=after_stability,
                      after_plugin=after_plugin, numpy=numpy_loaded, w2=r["w2"], help_rc=c[0])))
"""


def heavy(paths):
    return [p for p in paths if any(h in p for h in HEAVY)]


def test_import_and_stability_map_no_heavy_library():
    p = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["w2"] > 0
    assert heavy(r["after_import"]) == []
    assert heavy(r["after_stability"]) == []
    assert not r["numpy"], "stability() on scalars imported numpy"
    # the probe sees the heavy part once a plug-in command ran
    assert r["help_rc"] == 0
    assert any("teletune/_commands" in x for x in r["after_plugin"])
    assert any("libnlopt" in x for x in r["after_plugin"])
    print(f"import {r['import_ms']:.1f} ms, {len(r['after_import'])} shared objects "
          f"({len(r['after_plugin'])} with the commands)")
