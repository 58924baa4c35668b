import time, numpy as np
exec(open('_prof.py').read().split('print("sense"')[0])
import nav.vfh as V
orig = V._himm_window_density
acc = {"t":0.0,"n":0, "args":None}
def wrapped(*a):
    t0=time.perf_counter(); out=orig(*a); acc["t"]+=time.perf_counter()-t0; acc["n"]+=1; acc["args"]=a; return out
V._himm_window_density = wrapped
nv = Navigator(sc.nav_params()); nv.reset(sc.start, sc.goal)
frames=[robot.sense(0.1*k) for k in range(2,40)]
for f in frames: nv.step(f)
print("kernel in nav", acc["t"]/acc["n"]*1e6)
a = acc["args"]
for i,v in enumerate(a):
    print(i, type(v).__name__, getattr(v,'dtype',None), getattr(v,'shape',None), v if np.isscalar(v) else '', getattr(getattr(v,'flags',None),'c_contiguous',None))
print(tmin(lambda: orig(*a)))
