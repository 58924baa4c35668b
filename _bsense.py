import sys, time, statistics
import numpy as np
from benchmarks.bench_closed_loop import sense_cost
print([round(sense_cost(100, 500, 5)[0],1) for _ in range(3)])
