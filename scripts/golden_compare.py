"""Compares two folders written by scripts/golden_outputs.sh: deterministic files byte for byte,
timed outputs (benchmarks, demo and distributed logs) by JSON keys or with numbers masked."""
import os, re, sys, json, hashlib
a, b = sys.argv[1], sys.argv[2]
TIMED = re.compile(r'^(err_tilt90\.out|render2?\.out|bench_stereo|bench_pair|demo\.(out|err)|dist|net|terrain_\w+\.out|bench\.json|bench_pair\.json)')
def keys(x):
    if isinstance(x, dict): return {k: keys(v) for k, v in x.items()}
    if isinstance(x, list): return [keys(v) for v in x[:1]]
    return type(x).__name__
def masked(t):
    t = re.sub(r'\([0-9a-f]{12}(\+dirty)?\)', '(COMMIT)', t)
    t = re.sub(r'-?\d[\d,]*(\.\d+)?(e-?\d+)?', 'N', t)
    return re.sub(r'[ \t]+', ' ', t)
bad = 0
files = set()
for root, _, fs in os.walk(a):
    for f in fs: files.add(os.path.relpath(os.path.join(root, f), a))
for root, _, fs in os.walk(b):
    for f in fs: files.add(os.path.relpath(os.path.join(root, f), b))
for rel in sorted(files):
    pa, pb = os.path.join(a, rel), os.path.join(b, rel)
    if not os.path.exists(pa) or not os.path.exists(pb):
        print('MISSING', rel, 'in', 'old' if not os.path.exists(pa) else 'new'); bad += 1; continue
    da, db = open(pa,'rb').read(), open(pb,'rb').read()
    if da == db: continue
    if TIMED.match(rel):
        if rel.endswith('.json'):
            if keys(json.loads(da)) == keys(json.loads(db)): continue
        elif rel.endswith('.png'):
            continue
        else:
            ta, tb = masked(da.decode(errors='replace')), masked(db.decode(errors='replace'))
            if ta == tb: continue
    print('DIFF', rel); bad += 1
print('differences:', bad)
