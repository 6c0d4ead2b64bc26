import sys, time, numpy as np
sys.path.insert(0, "benchmarks")
from bench_transport_scale import explore_positions, trajectory_measures
t=time.time()
sc, Y, pos = explore_positions("large")
T = len(pos) - 1
(xu, au), (x1, a1) = trajectory_measures(pos, sc.M, T)
bN = np.full(len(Y), 1.0 / len(Y))
np.savez("/tmp/h13/lu.npz", x=xu, a=au, y=Y, b=bN)
print("built", xu.shape, Y.shape, time.time()-t)
