import time, dataclasses, math
import numpy as np
from nav.params import RobotParams
from sim.engine import Simulation
from benchmarks.bench_closed_loop import boxes_scenario
for suite in ("paper","sonar-ring","lidar"):
    sc = boxes_scenario(50, 0.6, np.random.default_rng(1))
    sc.nav = sc.nav.replace_in("robot", sensor_suite=suite)
    sim = Simulation(sc, seed=0)
    for _ in range(50): sim.step()
    t=time.perf_counter(); n=500
    for _ in range(n): sim.step()
    dt=(time.perf_counter()-t)/n
    m = sim.metrics()
    print(suite, f"{dt*1e6:.0f} us/step", sim.done, m.collisions, m.success if hasattr(m,'success') else '')
