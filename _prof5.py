import time, numpy as np
exec(open('_prof3.py').read().split('print("kernel in nav"')[0])
acc["t"]=0; acc["n"]=0
nv.reset(sc.start, sc.goal)
ts=[]
for f in frames:
    t0=time.perf_counter(); nv.step(f); ts.append(time.perf_counter()-t0)
print("step", np.median(ts)*1e6, "kernel", acc["t"]/acc["n"]*1e6)
a=list(acc["args"])
print("direct", tmin(lambda: orig(*a)))
import nav.navigator as N
print(N.__file__)
