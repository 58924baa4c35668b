import time, numpy as np
from benchmarks.bench_closed_loop import boxes_scenario, walls_scenario
from sim.world import World
from sim.robot import SimRobot
from sim.sensors import SensorRngs
from nav.navigator import Navigator
import sys
suite = sys.argv[1]
sc = boxes_scenario(49, 0.6, np.random.default_rng(7))
sc.nav = sc.nav.replace_in("robot", sensor_suite=suite)
world = World.from_scenario(sc)
robot = SimRobot(sc, world, SensorRngs.from_seed_sequence(np.random.SeedSequence(0)))
robot.sense(0.0)
def tmin(f, reps=30, inner=20):
    best=1e9
    for _ in range(reps):
        t0=time.perf_counter()
        for _ in range(inner): f()
        best=min(best,(time.perf_counter()-t0)/inner)
    return best*1e6
print("sense", tmin(lambda: robot.sense(0.5)))
if robot.scanners:
    sc0=robot.scanners[0]
    print(" cast", tmin(lambda: sc0.true_ranges(world, robot._x, robot._y, robot._h, 0.5)))
nv = Navigator(sc.nav_params()); nv.reset(sc.start, sc.goal)
fr = robot.sense(0.1)
nv.step(fr)
frames=[robot.sense(0.1*k) for k in range(2,40)]
def run():
    nv.reset(sc.start, sc.goal)
    for f in frames: nv.step(f)
print("nav step", tmin(run, 10, 1)/len(frames))
g = nv._grid
x,y,h = sc.start.x_m, sc.start.y_m, sc.start.heading_rad
import math
r = np.array(fr.laser_range_m if suite=="lidar" else fr.sonar_range_m+fr.ir_range_m if suite=='paper' else fr.sonar_range_m)
print("grid update", tmin(lambda: g.update_ranges(x,y,h,r)))
import cProfile, pstats
pr=cProfile.Profile(); pr.enable()
for _ in range(10): run()
pr.disable(); pstats.Stats(pr).sort_stats("tottime").print_stats(8)
