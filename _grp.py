import numpy as np, time
exec(open('_prof.py').read().split('print("sense"')[0])
import sim.sensors as S
from sim.world import RayFan
sc0 = robot.scanners[0]
ang = np.asarray(sc0.spec.angles_rad)
for gsz in (4, 8, 16, 32, 64):
    fan = RayFan(np.zeros((ang.size,2)), ang, np.arange(ang.size)//gsz)
    for rng_m in (30.0, 10.0, 5.0):
        f = lambda: world.cast_fan(fan, robot._x+5, robot._y+5, 0.3, rng_m, 0.5)
        print(gsz, rng_m, round(tmin(f, 10, 10),1))
