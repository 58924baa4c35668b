import time, numpy as np
exec(open('_prof.py').read().split('print("sense"')[0])
nv = Navigator(sc.nav_params()); nv.reset(sc.start, sc.goal)
frames=[robot.sense(0.1*k) for k in range(2,40)]
for f in frames: nv.step(f)
import dataclasses
for rep in range(3):
    nv.reset(sc.start, sc.goal)
    ts=[]
    for f in frames:
        t0=time.perf_counter(); nv.step(f); ts.append(time.perf_counter()-t0)
    print([round(t*1e6) for t in ts[:12]], round(np.median(ts)*1e6))
t0=time.perf_counter(); nv.reset(sc.start, sc.goal); print("reset", (time.perf_counter()-t0)*1e6)
