import numpy as np
exec(open('_prof.py').read().split('print("sense"')[0])
nv = Navigator(sc.nav_params()); g = nv._grid
fr = robot.sense(0.1); r = np.minimum(fr.laser_range_m, 4.0)/0.1
st = g._start_cells
samples = np.where(r > st, (r - st)/0.5 + 1, 1).sum()
print("samples", samples, "open-space", np.where(40 > st, (40 - st)/0.5 + 1, 1).sum(), "median range", np.median(fr.laser_range_m))
