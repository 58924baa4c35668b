import numpy as np, time
exec(open('_prof.py').read().split('print("sense"')[0])
sc0 = robot.scanners[0]
ang = np.asarray(sc0.spec.angles_rad)
rng = np.random.default_rng(0)
worst = 0
for trial in range(200):
    x, y = rng.uniform(0.5, 19.5, 2); h = rng.uniform(-4, 4)
    if world.inside_static(x, y): continue
    a = world.cast_scan(x, y, h, sc0._body_cos, sc0._body_sin, sc0._step_rad, 30.0, 0.0)
    b = world.cast_rays(np.array([x, y]), ang + h, 30.0, 0.0)
    fin = np.isfinite(b)
    assert (np.isfinite(a) == fin).all(), (trial, np.nonzero(np.isfinite(a) != fin))
    worst = max(worst, np.abs(a[fin]-b[fin]).max())
print("worst", worst)
print("cast_scan", tmin(lambda: world.cast_scan(6, 6, 0.3, sc0._body_cos, sc0._body_sin, sc0._step_rad, 30.0, 0.0)))
print("sense", tmin(lambda: robot.sense(0.5)))
