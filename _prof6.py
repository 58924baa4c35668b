import time, numpy as np
exec(open('_prof3.py').read().split('print("kernel in nav"')[0])
allargs=[]
def wrapped2(*a):
    allargs.append([x.copy() if isinstance(x,np.ndarray) and x.ndim==1 and x.size==1081 else x for x in a])
    t0=time.perf_counter(); out=orig(*a); allargs[-1].append(time.perf_counter()-t0); return out
V._himm_window_density = wrapped2
nv.reset(sc.start, sc.goal)
for f in frames: nv.step(f)
for a in allargs[:6]:
    t=a.pop()
    print(round(t*1e6), round(tmin(lambda: orig(*a), 5, 5)), a[2], a[4], a[5], a[8], np.isfinite(a[1]).sum())
