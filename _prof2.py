import time, numpy as np
exec(open('_prof.py').read().split('print("sense"')[0])
nv = Navigator(sc.nav_params()); nv.reset(sc.start, sc.goal)
frames=[robot.sense(0.1*k) for k in range(2,40)]
g = nv._grid; polar = nv._polar
x,y,h = sc.start.x_m, sc.start.y_m, sc.start.heading_rad
r = np.array(frames[0].laser_range_m)
print("update_ranges", tmin(lambda: g.update_ranges(x,y,h,r)))
print("update_window_density", tmin(lambda: g.update_window_density(x,y,h,r,polar,None)))
print("n finite", np.isfinite(r).sum(), np.nanmin(r), np.median(r))
